// Tensors: construction, element access, shapes, seeded random init, and misuse errors.
#include <doctest/doctest.h>

#include "autograd/ops.h"

using namespace ag;
using T = Tensor<float>;

TEST_CASE("construction and element access") {
  T t = T::from_values({2, 3}, {1, 2, 3, 4, 5, 6});
  CHECK(t.shape() == Shape{2, 3});
  CHECK(t.rank() == 2);
  CHECK(t.numel() == 6);
  CHECK(t.at({1, 2}) == 6);
  t.at({0, 1}) = 9;
  CHECK(t.data()[1] == 9);
  CHECK(T::scalar(2.5f).item() == 2.5f);
  CHECK(T::scalar(2.5f).rank() == 0);
  CHECK(T::zeros({2, 2}).to_vector() == std::vector<float>(4, 0.0f));
  CHECK(T::ones({3}).to_vector() == std::vector<float>(3, 1.0f));
  CHECK(T::full({1, 1, 1, 1, 1, 2}, 4.0f).rank() == 6);
}

TEST_CASE("misuse gives errors that name the problem") {
  CHECK_THROWS_WITH_AS(T::from_values({2, 2}, {1, 2, 3}), doctest::Contains("3 values for shape [2, 2]"), Error);
  T t = T::zeros({2, 3});
  CHECK_THROWS_WITH_AS(t.at({2, 0}), doctest::Contains("index 2 on axis 0 is out of range for shape [2, 3]"), Error);
  CHECK_THROWS_WITH_AS(t.at({0}), doctest::Contains("1 indices"), Error);
  CHECK_THROWS_WITH_AS(t.item(), doctest::Contains("not one element"), Error);
  CHECK_THROWS_WITH_AS(Shape({1, 1, 1, 1, 1, 1, 1}), doctest::Contains("rank 7"), Error);
  CHECK_THROWS_AS(T().shape(), Error);
  CHECK_THROWS_WITH_AS(add(T::zeros({2, 3}), T::zeros({4})),
                       doctest::Contains("add: shapes [2, 3] and [4] cannot be broadcast"), Error);
  CHECK_THROWS_WITH_AS(matmul(T::zeros({2, 3}), T::zeros({2, 3})),
                       doctest::Contains("matmul: inner dimensions differ in shapes [2, 3] and [2, 3]"), Error);
  CHECK_THROWS_WITH_AS(sum(t, 2), doctest::Contains("sum: axis 2 is out of range for shape [2, 3]"), Error);
  CHECK_THROWS_WITH_AS(
      gather(t, 1, Index(Shape{2, 1}, {0, 3})),
      doctest::Contains("gather: index 3 at flat position 1 is out of range for axis 1 of shape [2, 3]"), Error);
  CHECK_THROWS_WITH_AS(index_select(t, 0, Index({0, -1})), doctest::Contains("index -1 at position 1 is out of range"),
                       Error);
  CHECK_THROWS_WITH_AS(reshape(t, {4, -1}), doctest::Contains("cannot infer"), Error);
  CHECK_THROWS_WITH_AS(linear(t, T::zeros({4, 2})),
                       doctest::Contains("linear: weight of shape [4, 2] does not fit input [2, 3]"), Error);
  CHECK_THROWS_WITH_AS(cross(T::zeros({3, 2}), T::zeros({3, 2})), doctest::Contains("has size 2, not 3"), Error);
}

TEST_CASE("seeded random init is reproducible and has the right moments") {
  Rng a(42), b(42), c(43);
  T x = T::randn({1000}, a), y = T::randn({1000}, b), z = T::randn({1000}, c);
  CHECK(x.to_vector() == y.to_vector());
  CHECK(x.to_vector() != z.to_vector());
  // The stream is fixed across platforms and compilers: the first draws of seed 42 are pinned.
  Rng pinned(42);
  CHECK(pinned.next_u64() == 1546998764402558742ull);
  Rng normal(42);
  CHECK(normal.normal() == doctest::Approx(-0.30326306467873798).epsilon(1e-15));
  double mean = 0, var = 0;
  for (float v : x.to_vector()) mean += v;
  mean /= 1000;
  for (float v : x.to_vector()) var += (v - mean) * (v - mean);
  var /= 1000;
  CHECK(std::abs(mean) < 0.1);
  CHECK(std::abs(var - 1) < 0.1);
  Rng u(5);
  T w = T::uniform({1000}, u, -2, 3);
  for (float v : w.to_vector()) CHECK((v >= -2 && v < 3));
}

TEST_CASE("forward values known by hand") {
  T a = T::from_values({2, 2}, {1, 2, 3, 4}), b = T::from_values({2}, {10, 20});
  CHECK((a + b).to_vector() == std::vector<float>{11, 22, 13, 24});
  CHECK(matmul(a, a).to_vector() == std::vector<float>{7, 10, 15, 22});
  CHECK(transpose(a).to_vector() == std::vector<float>{1, 3, 2, 4});
  CHECK(sum(a, 0).to_vector() == std::vector<float>{4, 6});
  CHECK(max(a, 1).to_vector() == std::vector<float>{2, 4});
  CHECK(min(a).item() == 1);
  CHECK(mean(a).item() == doctest::Approx(2.5));
  CHECK(norm(T::from_values({2}, {3, 4}), 0).item() == doctest::Approx(5));
  CHECK(cross(T::from_values({3}, {1, 0, 0}), T::from_values({3}, {0, 1, 0})).to_vector() ==
        std::vector<float>{0, 0, 1});
  CHECK(permute(T::from_values({1, 2, 3}, {1, 2, 3, 4, 5, 6}), {2, 0, 1}).to_vector() ==
        std::vector<float>{1, 4, 2, 5, 3, 6});
  CHECK(concat<float>({a, reshape(b, {1, 2})}, 0).to_vector() == std::vector<float>{1, 2, 3, 4, 10, 20});
  CHECK(stack<float>({b, b}, 1).to_vector() == std::vector<float>{10, 10, 20, 20});
  T s = softmax(T::from_values({2}, {0, 0}));
  CHECK(s.to_vector() == std::vector<float>{0.5f, 0.5f});
  CHECK(gelu(T::scalar(1.0f)).item() == doctest::Approx(0.8413447).epsilon(1e-6));
  CHECK(cosine_similarity(T::zeros({3}), T::ones({3}), 0).item() == 0);
}
