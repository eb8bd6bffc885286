// The C++ helper's config validation and save-blob reader.
#include <gtest/gtest.h>

#include "hilorl/cpp/plugin.hpp"

using namespace hilorl::sdk;

TEST(Config, DefaultsAreResolved) {
  Config c("", R"({"a": 1, "b": {"c": 2}})", "x.y");
  EXPECT_EQ(c.get<int>("a"), 1);
  EXPECT_EQ(c.json_value()["b"]["c"], 2);
}

TEST(Config, NestedKeysMergeAndUnknownNestedKeyIsNamed) {
  Config c(R"({"b": {"c": 5}})", R"({"a": 1, "b": {"c": 2, "d": 3}})", "x");
  EXPECT_EQ(c.json_value()["b"]["c"], 5);
  EXPECT_EQ(c.json_value()["b"]["d"], 3);
  try {
    Config bad(R"({"b": {"dd": 5}})", R"({"a": 1, "b": {"c": 2, "d": 3}})", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'x.b.dd'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'd'?"), std::string::npos) << e.what();
  }
}

TEST(Config, WrongTypeNamesTheKey) {
  Config c(R"({"a": "one"})", R"({"a": 1})", "x");
  try {
    c.get<int>("a");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.a"), std::string::npos);
  }
}

TEST(Config, ChoiceMapsANamedOptionAndNamesTheKeyOtherwise) {
  enum class Mode { slow, fast };
  const std::initializer_list<std::pair<const char*, Mode>> modes = {{"slow", Mode::slow}, {"fast", Mode::fast}};
  EXPECT_EQ(Config(R"({"m": "fast"})", R"({"m": "slow"})", "x").choice<Mode>("m", modes), Mode::fast);
  EXPECT_EQ(Config("", R"({"m": "slow"})", "x").choice<Mode>("m", modes), Mode::slow);
  for (const char* bad : {R"({"m": "medium"})", R"({"m": 3})"}) {
    try {
      Config(bad, R"({"m": "slow"})", "x").choice<Mode>("m", modes);
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.status, HLR_ERR_INVALID_ARGUMENT);
      EXPECT_NE(std::string(e.what()).find("x.m"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("\"slow\", \"fast\""), std::string::npos) << e.what();
    }
  }
}

TEST(Config, NonObjectIsRejected) {
  EXPECT_THROW(Config("[1,2]", "{}", "x"), Error);
}

TEST(Config, FarKeysGetNoSuggestion) {
  try {
    Config("{\"zzzzzzzz\": 1}", R"({"alpha": 1})", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("did you mean"), std::string::npos) << e.what();
  }
}

TEST(Blob, ReaderRejectsTruncationAndBadMagic) {
  Writer w;
  w.put<uint32_t>(0xABCD);
  w.put<uint32_t>(1);
  w.put_vector(std::vector<double>{1, 2, 3});
  Reader ok(w.bytes.data(), w.bytes.size(), "t");
  ok.expect_magic(0xABCD, 1);
  EXPECT_EQ(ok.get_vector<double>().size(), 3u);
  ok.expect_end();
  for (size_t cut = 0; cut < w.bytes.size(); ++cut) {
    Reader r(w.bytes.data(), cut, "t");
    EXPECT_THROW({
      r.expect_magic(0xABCD, 1);
      r.get_vector<double>();
    }, Error) << "cut at " << cut;
  }
  Reader bad(w.bytes.data(), w.bytes.size(), "t");
  EXPECT_THROW(bad.expect_magic(0xBEEF, 1), Error);
}

TEST(Blob, SealedBlobRejectsEveryFlippedByteAndCut) {
  Writer w;
  w.put<uint32_t>(0xABCD);
  w.put<uint32_t>(1);
  w.put<double>(2.5);
  w.seal();
  ASSERT_EQ(w.bytes.size(), 4u + 4 + 8 + 8);
  Reader ok = Reader::sealed(w.bytes.data(), w.bytes.size(), "t");
  ok.expect_magic(0xABCD, 1);
  EXPECT_EQ(ok.get<double>(), 2.5);
  ok.expect_end();  // the checksum is not part of the body
  const auto message = [](std::vector<uint8_t> b, size_t n) {
    try {
      Reader::sealed(b.data(), n, "t").expect_magic(0xABCD, 1);
    } catch (const Error& e) {
      EXPECT_EQ(e.status, HLR_ERR_CORRUPT);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  for (size_t i = 0; i < w.bytes.size(); ++i) {
    std::vector<uint8_t> b = w.bytes;
    b[i] ^= 0x01;
    const std::string m = message(b, b.size());
    EXPECT_NE(m, "accepted") << "byte " << i;
    // A foreign blob names its magic; a damaged version, body or checksum names the checksum.
    if (i >= 4) {
      EXPECT_NE(m.find("checksum mismatch"), std::string::npos) << m;
    }
  }
  for (size_t n = 0; n < w.bytes.size(); ++n) EXPECT_NE(message(w.bytes, n), "accepted") << "length " << n;
  EXPECT_NE(message(w.bytes, 3).find("truncated"), std::string::npos);
  // An intact blob of another format version says so.
  Writer v2;
  v2.put<uint32_t>(0xABCD), v2.put<uint32_t>(2), v2.seal();
  EXPECT_NE(message(v2.bytes, v2.bytes.size()).find("unsupported format version 2"), std::string::npos);
}
