#include "nn/module.h"

namespace nn {

template <typename T>
void Module<T>::register_parameter(const std::string& name, Tensor<T>* p) {
  AG_CHECK(p && p->defined(), "register_parameter: parameter '", name, "' is undefined");
  for (auto& [n, q] : parameters_) AG_CHECK(n != name, "register_parameter: '", name, "' is registered twice");
  p->set_requires_grad();
  parameters_.emplace_back(name, p);
}

template <typename T>
void Module<T>::register_module(const std::string& name, Module* child) {
  for (auto& [n, c] : children_) AG_CHECK(n != name, "register_module: '", name, "' is registered twice");
  children_.emplace_back(name, child);
}

template <typename T>
void Module<T>::visit(const std::string& prefix, const std::function<void(const std::string&, Tensor<T>&)>& f) {
  for (auto& [name, p] : parameters_) f(prefix + name, *p);
  for (auto& [name, child] : children_) child->visit(prefix + name + ".", f);
}

template <typename T>
void Module<T>::visit_parameters(const std::function<void(const std::string&, Tensor<T>&)>& f) {
  visit("", f);
}

template <typename T>
std::vector<std::pair<std::string, Tensor<T>*>> Module<T>::named_parameters() {
  std::vector<std::pair<std::string, Tensor<T>*>> out;
  visit_parameters([&](const std::string& name, Tensor<T>& p) { out.emplace_back(name, &p); });
  return out;
}

template <typename T>
Tensor<T>& Module<T>::parameter(const std::string& name) {
  for (auto& [n, p] : named_parameters())
    if (n == name) return *p;
  ag::fail("Module: no parameter named '", name, "'");
}

template <typename T>
int64_t Module<T>::parameter_count() {
  int64_t n = 0;
  visit_parameters([&](const std::string&, Tensor<T>& p) { n += p.numel(); });
  return n;
}

template <typename T>
void Module<T>::zero_grad() {
  visit_parameters([](const std::string&, Tensor<T>& p) { p.zero_grad(); });
}

template <typename T>
void Module<T>::reseed(uint64_t seed) {
  reseed_self(seed);
  for (auto& [name, child] : children_) {
    uint64_t h = seed ^ 0x9E3779B97F4A7C15ull;  // mix in the child's name (FNV-1a)
    for (char ch : name) h = (h ^ uint8_t(ch)) * 0x100000001b3ull;
    child->reseed(h);
  }
}

template <typename T>
void Module<T>::train(bool on) {
  training_ = on;
  for (auto& [name, child] : children_) child->train(on);
}

template class Module<float>;
template class Module<double>;

}  // namespace nn
