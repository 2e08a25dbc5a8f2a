#include "seamesh/mapping/map_eval.h"

#include <gtest/gtest.h>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

TEST(ParseFrameList, IndicesAndRanges) {
  EXPECT_EQ(parse_frame_list("3", 10), (std::vector<size_t>{3}));
  EXPECT_EQ(parse_frame_list("0-2,7,5-6", 10), (std::vector<size_t>{0, 1, 2, 5, 6, 7}));
  EXPECT_EQ(parse_frame_list("4-4, 2 ,1-3", 10), (std::vector<size_t>{1, 2, 3, 4}));
  EXPECT_EQ(parse_frame_list("0-9", 10).size(), 10u);
}

TEST(ParseFrameList, BadTokensAreNamed) {
  const auto message = [](const std::string& list, size_t n) {
    try {
      parse_frame_list(list, n);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("0-9,x3", 100).find("'x3'"), std::string::npos) << message("0-9,x3", 100);
  EXPECT_NE(message("9-3", 100).find("'9-3'"), std::string::npos);
  EXPECT_NE(message("9-3", 100).find("goes down"), std::string::npos);
  EXPECT_NE(message("0-100", 100).find("'0-100'"), std::string::npos);
  EXPECT_NE(message("0-100", 100).find("99"), std::string::npos);
  EXPECT_NE(message("1,,2", 100).find("empty"), std::string::npos);
  EXPECT_NE(message("", 100).find("empty"), std::string::npos);
  EXPECT_NE(message("-3", 100).find("'-3'"), std::string::npos);
  EXPECT_NE(message("1-2-3", 100).find("'1-2-3'"), std::string::npos);
  EXPECT_NE(message("0", 0).find("no frames"), std::string::npos);
}

}  // namespace
}  // namespace seamesh
