#include "harness/junit.h"

#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xmlschemas.h>

#include <memory>
#include <string>

namespace trigait::harness {
namespace {

// The parsed document, or null with `error` saying why.
using XmlDocument = std::unique_ptr<xmlDoc, decltype(&xmlFreeDoc)>;
XmlDocument Parse(const std::string& xml) {
  return XmlDocument(xmlReadMemory(xml.data(), static_cast<int>(xml.size()), "junit.xml", "UTF-8",
                                   XML_PARSE_NONET),
                     &xmlFreeDoc);
}

// True if `document` is valid against tests/data/junit.xsd (the JUnit structure CI reads).
bool ValidJUnit(xmlDoc* document) {
  const std::string schema_path = std::string(TRIGAIT_SOURCE_DIR) + "/tests/data/junit.xsd";
  std::unique_ptr<xmlSchemaParserCtxt, decltype(&xmlSchemaFreeParserCtxt)> parser(
      xmlSchemaNewParserCtxt(schema_path.c_str()), &xmlSchemaFreeParserCtxt);
  std::unique_ptr<xmlSchema, decltype(&xmlSchemaFree)> schema(xmlSchemaParse(parser.get()),
                                                              &xmlSchemaFree);
  if (!schema) return false;
  std::unique_ptr<xmlSchemaValidCtxt, decltype(&xmlSchemaFreeValidCtxt)> validator(
      xmlSchemaNewValidCtxt(schema.get()), &xmlSchemaFreeValidCtxt);
  return xmlSchemaValidateDoc(validator.get(), document) == 0;
}

std::string Attribute(xmlNode* node, const char* name) {
  xmlChar* value = xmlGetProp(node, reinterpret_cast<const xmlChar*>(name));
  if (value == nullptr) return "";
  std::string text(reinterpret_cast<const char*>(value));
  xmlFree(value);
  return text;
}

std::string Name(xmlNode* node) { return reinterpret_cast<const char*>(node->name); }

// The element children of `node` named `name`.
std::vector<xmlNode*> Children(xmlNode* node, const std::string& name) {
  std::vector<xmlNode*> children;
  for (xmlNode* child = node->children; child != nullptr; child = child->next) {
    if (child->type == XML_ELEMENT_NODE && Name(child) == name) children.push_back(child);
  }
  return children;
}

// What a schema cannot say: every count attribute agrees with the cases under it.
void ExpectCountsAgree(xmlDoc* document) {
  xmlNode* root = xmlDocGetRootElement(document);
  int all_tests = 0;
  int all_failures = 0;
  for (xmlNode* suite : Children(root, "testsuite")) {
    const auto cases = Children(suite, "testcase");
    int failures = 0;
    for (xmlNode* test : cases) failures += Children(test, "failure").empty() ? 0 : 1;
    EXPECT_EQ(Attribute(suite, "tests"), std::to_string(cases.size()));
    EXPECT_EQ(Attribute(suite, "failures"), std::to_string(failures));
    all_tests += static_cast<int>(cases.size());
    all_failures += failures;
  }
  EXPECT_EQ(Attribute(root, "tests"), std::to_string(all_tests));
  EXPECT_EQ(Attribute(root, "failures"), std::to_string(all_failures));
}

std::vector<CheckOutcome> TwoChecksOneFailing() {
  CheckOutcome pass;
  pass.check = {"multiview", "accuracy.multiview.rmse_mm", -1e300, 58.0, 12};
  pass.found = true;
  pass.value = 50.4497;
  pass.pass = true;
  CheckOutcome fail;
  fail.check = {"fused positions per joint", "fused.min", 950.0, 1e300, 20};
  fail.found = true;
  fail.value = 940.0;
  fail.pass = false;
  return {pass, fail};
}

TEST(JUnitTest, AFailedCheckIsAFailureWithItsValueAndLimit) {
  const std::string xml =
      JUnitXml("trigait run paper_walk", {ChecksSuite("paper_walk", TwoChecksOneFailing())},
               "2026-12-23T21:04:05");
  const XmlDocument document = Parse(xml);
  ASSERT_NE(document, nullptr) << xml;
  EXPECT_TRUE(ValidJUnit(document.get())) << xml;
  ExpectCountsAgree(document.get());
  xmlNode* suite = Children(xmlDocGetRootElement(document.get()), "testsuite").at(0);
  EXPECT_EQ(Attribute(suite, "name"), "paper_walk.checks");
  const auto cases = Children(suite, "testcase");
  ASSERT_EQ(cases.size(), 2u);
  EXPECT_TRUE(Children(cases[0], "failure").empty());
  const auto failure = Children(cases[1], "failure");
  ASSERT_EQ(failure.size(), 1u);
  EXPECT_EQ(Attribute(failure[0], "message"), "fused.min = 940 (min 950)");
  EXPECT_EQ(Attribute(failure[0], "type"), "check_failed");
}

TEST(JUnitTest, ARegressedMetricFailsEveryOtherPassesWithItsChange) {
  Comparison comparison;
  comparison.scenario = "paper_walk";
  comparison.baseline_name = "scenarios/baselines/paper_walk.json";
  MetricComparison regressed;
  regressed.path = "accuracy.filtered.rmse_mm";
  regressed.baseline = 47.9327;
  regressed.result = 50.33;
  regressed.tolerance = 0.958654;
  regressed.better = Better::kLower;
  regressed.verdict = Verdict::kRegressed;
  MetricComparison same = regressed;
  same.path = "timing.max_error_ms";
  same.result = same.baseline;
  same.verdict = Verdict::kIdentical;
  comparison.metrics = {regressed, same};
  const std::string xml =
      JUnitXml("trigait compare paper_walk", {ComparisonSuite(comparison)}, "2026-12-23T21:04:05");
  const XmlDocument document = Parse(xml);
  ASSERT_NE(document, nullptr) << xml;
  EXPECT_TRUE(ValidJUnit(document.get())) << xml;
  ExpectCountsAgree(document.get());
  const auto cases =
      Children(Children(xmlDocGetRootElement(document.get()), "testsuite").at(0), "testcase");
  ASSERT_EQ(cases.size(), 2u);
  EXPECT_EQ(Attribute(cases[0], "classname"), "paper_walk.baseline.accuracy");
  const auto failure = Children(cases[0], "failure");
  ASSERT_EQ(failure.size(), 1u);
  const std::string message = Attribute(failure[0], "message");
  EXPECT_NE(message.find("47.9327 -> 50.33"), std::string::npos) << message;
  EXPECT_NE(message.find("tolerance 0.958654"), std::string::npos) << message;
  EXPECT_TRUE(Children(cases[1], "failure").empty());
  EXPECT_EQ(Children(cases[1], "system-out").size(), 1u);
}

// Names with XML's special characters (and a control character XML cannot carry) stay a
// valid document whose attributes read back as written.
TEST(JUnitTest, SpecialCharactersAreEscaped) {
  std::vector<CheckOutcome> outcomes = TwoChecksOneFailing();
  outcomes[1].check.name = "a <b> & \"c\" 'd'\x01";
  const std::string xml =
      JUnitXml("run <&>", {ChecksSuite("s&<", outcomes)}, "2026-12-23T21:04:05");
  const XmlDocument document = Parse(xml);
  ASSERT_NE(document, nullptr) << xml;
  EXPECT_TRUE(ValidJUnit(document.get())) << xml;
  xmlNode* root = xmlDocGetRootElement(document.get());
  EXPECT_EQ(Attribute(root, "name"), "run <&>");
  const auto cases = Children(Children(root, "testsuite").at(0), "testcase");
  EXPECT_EQ(Attribute(cases.at(1), "name"), "a <b> & \"c\" 'd'?");
}

// The schema itself refuses what CI would refuse (so the tests above can fail).
TEST(JUnitTest, TheSchemaRefusesAReportWithoutCounts) {
  const XmlDocument document = Parse(
      "<?xml version=\"1.0\"?><testsuites><testsuite name=\"x\"><testcase name=\"y\" "
      "classname=\"z\"/></testsuite></testsuites>");
  ASSERT_NE(document, nullptr);
  EXPECT_FALSE(ValidJUnit(document.get()));
}

}  // namespace
}  // namespace trigait::harness
