// Test helper: a planner instance over its C table (tests/common/plugin_component.hpp), with the
// two-call idioms done once and their statuses checked.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "../common/plugin_component.hpp"

namespace hilorl_test {

struct PlannerHandle : Instance<hlr_planner_api> {
  using Instance::Instance;
  hlr_planner_params params() const {
    hlr_planner_params p{};
    p.struct_size = sizeof(p);
    EXPECT_EQ(api_->params(self_, &p), HLR_OK);
    return p;
  }
  std::vector<uint8_t> save() const {
    uint64_t size = 0;
    EXPECT_EQ(api_->save(self_, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
    std::vector<uint8_t> b(size);
    EXPECT_EQ(api_->save(self_, b.data(), b.size(), &size), HLR_OK);
    return b;
  }
  // explain: indices and formula through the two-call idiom.
  std::pair<std::vector<uint32_t>, std::string> explain(uint32_t option) const {
    uint32_t count = 0;
    uint64_t fsize = 0;
    api_->explain(self_, option, nullptr, 0, &count, nullptr, 0, &fsize);
    std::vector<uint32_t> idx(count);
    std::string f(fsize, '\0');
    EXPECT_EQ(api_->explain(self_, option, idx.data(), count, &count, f.data(), fsize, &fsize), HLR_OK) << last_error();
    f.resize(fsize - 1);
    return {idx, f};
  }
};

}  // namespace hilorl_test
