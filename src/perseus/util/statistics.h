// Small order statistics shared by the modules (each had its own copy).
#pragma once

#include <algorithm>
#include <vector>

namespace perseus {

// The median of a copy of `values`, as element n / 2 of the sorted values (the upper of the two
// middle ones for an even count: always one of the values, no averaging); `if_empty` when there
// are none. O(n) (std::nth_element).
template <class T>
T Median(std::vector<T> values, T if_empty = T(0)) {
  if (values.empty()) return if_empty;
  const auto middle = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace perseus
