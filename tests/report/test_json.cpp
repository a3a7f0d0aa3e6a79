#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

using sylva::report::Json;

TEST_CASE("Json writes and parses back") {
  Json j;
  j["count"] = 3;
  j["mean"] = 0.125;
  j["name"] = "a\"b";
  j["list"] = std::vector<double>{1.5, 2};
  j["nan"] = std::nan("");
  const std::string text = j.dump(-1);
  CHECK(text == R"({"count":3,"list":[1.5,2],"mean":0.125,"name":"a\"b","nan":null})");
  const Json back = Json::parse(j.dump());
  CHECK(back.at("count").number() == 3);
  CHECK(back.at("list").at(0).number() == 1.5);
  CHECK(back.at("name").string() == "a\"b");
  CHECK(back.at("nan").is_null());
  CHECK_THROWS_WITH_AS(Json::parse("{\"a\": }"), "JSON: unexpected character '}' at byte 6", sylva::Error);
  CHECK_THROWS_AS(Json::parse("[1,2"), sylva::Error);
}
