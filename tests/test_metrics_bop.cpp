// BOP and PVN3D-style metrics against the golden values that bop_toolkit (commit cea62d6) and
// the PVN3D evaluation code produce on the real LM-O files in tests/data/lmo (see its README):
// per-estimate errors, recalls per threshold and per object, AR, ADD(S) accuracy and AUC.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "core/error.h"
#include "src/cli/score.h"
#include "src/io/bop_results.h"
#include "core/json.h"
#include "src/metrics/bop_evaluation.h"
#include "src/metrics/pvn3d_metrics.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

const std::string kLmo = test_data_dir() + "/lmo";
const std::string kMegaPose = kLmo + "/results/cnos-fastsammegapose_lmo-test_16ab01bd-f020-4194-9750-d42fc7f875d2.csv";
const std::string kGtResults = kLmo + "/results/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv";

// Relative 1e-10 for values computed with the same formulas in a different summation order.
void expect_close(double got, double want, const std::string& what) {
  if (std::isinf(want)) {
    EXPECT_TRUE(std::isinf(got)) << what << ": got " << got << ", want inf";
    return;
  }
  EXPECT_NEAR(got, want, 1e-10 * std::max(1.0, std::abs(want))) << what;
}

class BopMetrics : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new BopDataset(load_bop_dataset(kLmo));
    megapose_ = new std::vector<BopEstimate>(read_bop_results(kMegaPose));
  }
  static void TearDownTestSuite() {
    delete data_;
    delete megapose_;
  }
  // Each error type is computed once for the whole suite.
  static const std::vector<BopEstimateErrors>& errors(BopErrorType t) {
    static std::map<BopErrorType, std::vector<BopEstimateErrors>> cache;
    auto it = cache.find(t);
    if (it == cache.end()) it = cache.emplace(t, calc_bop_errors(*data_, *megapose_, t)).first;
    return it->second;
  }
  static BopDataset* data_;
  static std::vector<BopEstimate>* megapose_;
};
BopDataset* BopMetrics::data_ = nullptr;
std::vector<BopEstimate>* BopMetrics::megapose_ = nullptr;

TEST_F(BopMetrics, DatasetAndResultsAreRead) {
  EXPECT_EQ(data_->targets.size(), 1445u);
  EXPECT_EQ(data_->models.size(), 8u);
  EXPECT_EQ(data_->models.at(1).size(), 2825u);  // models_eval/obj_000001.ply vertices
  EXPECT_EQ(data_->symmetries.at(10).size(), 2u);  // identity + one discrete symmetry
  EXPECT_EQ(data_->symmetries.at(1).size(), 1u);
  EXPECT_EQ(megapose_->size(), 1645u);
}

// Every per-estimate error of bop_toolkit's errors_000002.json, same estimates in the same order.
TEST_F(BopMetrics, PerEstimateErrorsMatchBopToolkit) {
  for (const char* name : {"mssd", "mspd", "add", "adi"}) {
    const Json want = Json::parse_file(kLmo + "/expected/errors_" + name + "_cnos-fastsammegapose.json");
    const auto& got = errors(parse_bop_error(name));
    ASSERT_EQ(got.size(), want.size()) << name;
    for (size_t i = 0; i < got.size(); ++i) {
      const Json& w = want[i];
      const std::string what = std::string(name) + " estimate " + std::to_string(i);
      ASSERT_EQ(got[i].im_id, w.at("im_id").integer()) << what;
      ASSERT_EQ(got[i].obj_id, w.at("obj_id").integer()) << what;
      ASSERT_EQ(got[i].est_id, w.at("est_id").integer()) << what;
      ASSERT_EQ(got[i].errors.size(), w.at("errors").object().size()) << what;
      for (const auto& [gt, e] : w.at("errors").object())
        expect_close(got[i].errors.at(std::stoi(gt)), e[0].number(), what + " gt " + gt);
    }
  }
}

void expect_recall(const BopRecall& got, const Json& want, const std::string& what) {
  EXPECT_EQ(got.tp_count, want.at("tp_count").integer()) << what;
  EXPECT_EQ(got.targets_count, want.at("targets_count").integer()) << what;
  EXPECT_EQ(got.gt_count, want.at("gt_count").integer()) << what;
  EXPECT_NEAR(got.recall, want.at("recall").number(), 1e-12) << what;
  ASSERT_EQ(got.obj_recalls.size(), want.at("obj_recalls").object().size()) << what;
  for (const auto& [obj, r] : want.at("obj_recalls").object())
    EXPECT_NEAR(got.obj_recalls.at(std::stoi(obj)), r.number(), 1e-12) << what << " object " << obj;
}

TEST_F(BopMetrics, RecallsAndAverageRecallMatchBopToolkit) {
  const Json golden = Json::parse_file(kLmo + "/expected/bop19_scores.json").at("cnos-fastsammegapose");
  for (const char* name : {"mssd", "mspd", "add", "adi", "ad"}) {
    const BopScore s = score_bop_errors(*data_, errors(parse_bop_error(name)), parse_bop_error(name));
    const auto& per = golden.at(name).at("per_threshold").object();
    ASSERT_EQ(s.per_threshold.size(), per.size()) << name;
    for (const BopRecall& r : s.per_threshold) {
      char key[32];
      std::snprintf(key, sizeof key, "%g", r.threshold);
      expect_recall(r, golden.at(name).at("per_threshold").at(key), std::string(name) + "@" + key);
    }
    if (golden.at(name).has("average_recall")) {
      EXPECT_NEAR(s.average_recall, golden.at(name).at("average_recall").number(), 1e-12) << name;
    }
  }
}

TEST_F(BopMetrics, AverageRecallsEqualTheOfficialBopNumbers) {
  EXPECT_NEAR(score_bop_errors(*data_, errors(BopErrorType::MSSD), BopErrorType::MSSD).average_recall, 0.49411764705882344, 1e-12);
  EXPECT_NEAR(score_bop_errors(*data_, errors(BopErrorType::MSPD), BopErrorType::MSPD).average_recall, 0.6067128027681661, 1e-12);
}

TEST_F(BopMetrics, GroundTruthAsResultsScoresOne) {
  const Json golden = Json::parse_file(kLmo + "/expected/bop19_scores.json").at("gt-pbrreal-rgb-mmodel");
  const auto gt = read_bop_results(kGtResults);
  const auto mssd = calc_bop_errors(*data_, gt, BopErrorType::MSSD);
  expect_recall(calc_bop_recall(*data_, mssd, BopErrorType::MSSD, 0.05),
                golden.at("mssd").at("per_threshold").at("0.05"), "gt mssd@0.05");
  const auto mspd = calc_bop_errors(*data_, gt, BopErrorType::MSPD);
  expect_recall(calc_bop_recall(*data_, mspd, BopErrorType::MSPD, 5.0), golden.at("mspd").at("per_threshold").at("5"),
                "gt mspd@5");
}

TEST_F(BopMetrics, Pvn3dAddAccuracyAndAucMatchGolden) {
  const Json golden = Json::parse_file(kLmo + "/expected/pvn3d_style_add_auc_cnos-fastsammegapose.json");
  const Pvn3dScores s = score_pvn3d(*data_, *megapose_);
  const auto& targets = golden.at("per_target").array();
  ASSERT_EQ(s.per_target.size(), targets.size());
  for (size_t i = 0; i < targets.size(); ++i) {
    ASSERT_EQ(s.per_target[i].im_id, targets[i].at("im_id").integer());
    ASSERT_EQ(s.per_target[i].obj_id, targets[i].at("obj_id").integer());
    expect_close(s.per_target[i].add_m, targets[i].at("add_m").number(), "add target " + std::to_string(i));
    expect_close(s.per_target[i].adds_m, targets[i].at("adds_m").number(), "adds target " + std::to_string(i));
  }
  for (const auto& [obj, w] : golden.at("per_object").object()) {
    const Pvn3dObjectScores& o = s.per_object.at(std::stoi(obj));
    EXPECT_EQ(o.n, w.at("n").integer()) << obj;
    EXPECT_EQ(o.symmetric, w.at("sym").boolean()) << obj;
    expect_close(o.auc_add, w.at("auc_add").number(), "auc_add " + obj);
    expect_close(o.auc_adds, w.at("auc_adds").number(), "auc_adds " + obj);
    expect_close(o.auc_add_s, w.at("auc_add_s").number(), "auc_add_s " + obj);
    expect_close(o.acc_add_0p1d, w.at("acc_add_0p1d").number(), "acc_add " + obj);
    expect_close(o.acc_adds_0p1d, w.at("acc_adds_0p1d").number(), "acc_adds " + obj);
    expect_close(o.acc_add_s_0p1d, w.at("acc_add_s_0p1d").number(), "acc_add_s " + obj);
  }
  const Json& all = golden.at("all");
  EXPECT_EQ(s.n, all.at("n").integer());
  expect_close(s.auc_add_s_pooled, all.at("auc_add_s_pooled").number(), "pooled AUC");
  expect_close(s.mean_over_objects_auc_add_s, all.at("mean_over_objects_auc_add_s").number(), "mean AUC");
  expect_close(s.mean_over_objects_acc_add_s_0p1d, all.at("mean_over_objects_acc_add_s_0p1d").number(), "mean acc");
}

TEST(Pvn3dAuc, VocapUnitVectors) {
  const Json golden = Json::parse_file(kLmo + "/expected/pvn3d_style_add_auc_cnos-fastsammegapose.json");
  for (const auto& [name, c] : golden.at("auc_unit_tests").object())
    EXPECT_NEAR(vocap_auc(c.at("dists_m").numbers()), c.at("auc").number(), 1e-12) << name;
  EXPECT_EQ(vocap_auc({}), 0.0);
}

TEST(ScoreCommand, ScoresTheGroundTruthFileAndRejectsBadInput) {
  testing::internal::CaptureStdout();
  EXPECT_EQ(cmd_score({"--bop", kLmo, "--results", kGtResults, "--errors", "mssd"}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("AR_mssd = 1"), std::string::npos) << out;
  EXPECT_NE(out.find("ADD(S) AUC pooled"), std::string::npos) << out;
  EXPECT_THROW(cmd_score({"--bop", kLmo}), std::runtime_error);
  EXPECT_THROW(cmd_score({"--bop", kLmo, "--results", kLmo + "/missing.csv"}), std::runtime_error);
  EXPECT_THROW(cmd_score({"--bop", kLmo, "--results", kGtResults, "--errors", "vsd"}), std::runtime_error);
  EXPECT_THROW(cmd_score({"--bop", "/nonexistent", "--results", kGtResults}), std::runtime_error);
  EXPECT_THROW(read_bop_results(kLmo + "/camera.json"), Error);  // not a results CSV
}

}  // namespace
}  // namespace vkpose
