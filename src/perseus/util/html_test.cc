#include "perseus/util/html.h"

#include <gtest/gtest.h>

namespace perseus {
namespace {

TEST(Html, EscapesTheCharactersThatEndTextOrAnAttribute) {
  EXPECT_EQ(HtmlEscape("a < b & \"c\" > d"), "a &lt; b &amp; &quot;c&quot; &gt; d");
  EXPECT_EQ(HtmlEscape("plain text, 12 mm"), "plain text, 12 mm");
}

}  // namespace
}  // namespace perseus
