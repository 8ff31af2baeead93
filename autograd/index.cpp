#include "autograd/ops.h"

namespace ag {

Index::Index(Shape s, std::vector<int64_t> v) : shape(s), values(std::move(v)) {
  AG_CHECK(int64_t(values.size()) == shape.numel(), "Index: ", values.size(), " values for shape ", shape);
}

Mask::Mask(Shape s, std::vector<uint8_t> v) : shape(s), values(std::move(v)) {
  AG_CHECK(int64_t(values.size()) == shape.numel(), "Mask: ", values.size(), " values for shape ", shape);
}

}  // namespace ag
