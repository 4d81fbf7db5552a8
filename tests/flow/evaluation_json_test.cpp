// The Evaluation JSON codec: round trips (done and failed), and the files earlier versions wrote.
#include "levelmorph/evaluation_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "levelmorph/error.h"

namespace lm {
namespace {

using nlohmann::json;

void expectSame(const Evaluation& a, const Evaluation& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.objectives, b.objectives);
  EXPECT_EQ(a.diagnostics, b.diagnostics);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.note, b.note);
  EXPECT_EQ(a.seconds, b.seconds);
  EXPECT_EQ(a.workDir, b.workDir);
  EXPECT_EQ(a.startedFrom, b.startedFrom);
}

TEST(EvaluationJson, DoneRoundTrip) {
  Evaluation e;
  e.status = Evaluation::Status::Done;
  e.objectives = {{"cd", 0.4512345678901234}, {"mdot", 1e-3}};
  e.diagnostics = {{"cells", 12345}, {"layer_coverage", -1}};
  e.note = "Cd not converged";
  e.seconds = 12.5;
  e.workDir = "/run/evals/7";
  expectSame(evaluationFromJson(evaluationToJson(e), "x"), e);
  const json j = evaluationToJsonValue(e);
  EXPECT_EQ(j["status"], "done");
  EXPECT_FALSE(j.contains("reason"));  // written only when there is one
  EXPECT_FALSE(j.contains("evaluator"));
  EXPECT_FALSE(j.contains("started_from"));  // a cold start writes nothing
}

TEST(EvaluationJson, WarmStartSourceRoundTrips) {
  Evaluation e;
  e.status = Evaluation::Status::Done;
  e.objectives = {{"cd", 0.8}};
  e.diagnostics = {{"warm_start", 1}};
  e.workDir = "/run/path/frame_003";
  e.startedFrom = "/run/path/frame_002/412";
  const json j = evaluationToJsonValue(e);
  EXPECT_EQ(j["started_from"], "/run/path/frame_002/412");
  expectSame(evaluationFromJson(evaluationToJson(e), "x"), e);
}

TEST(EvaluationJson, FailedRoundTrip) {
  Evaluation e;
  e.status = Evaluation::Status::Failed;
  e.reason = "simpleFoam diverged: floating-point exception (signal 8) at iteration 41 (see log.simpleFoam)";
  e.diagnostics = {{"cells", 9000}};
  e.seconds = 3;
  e.workDir = "/w";
  const Evaluation r = evaluationFromJson(evaluationToJson(e), "x");
  expectSame(r, e);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.objectives.empty());
  // A failure that lost its reason still says it failed.
  Evaluation bare;
  EXPECT_EQ(evaluationFromJson(evaluationToJson(bare), "x").reason, "failed (no reason given)");
}

TEST(EvaluationJson, EvaluatorAndShapeAreExtraFields) {
  Evaluation e;
  e.status = Evaluation::Status::Done;
  e.objectives = {{"volume", 2}};
  const json j = evaluationToJsonValue(e, "geometric:volume", "frames/frame_003.stl");
  EXPECT_EQ(j["evaluator"], "geometric:volume");
  EXPECT_EQ(j["shape"], "frames/frame_003.stl");
  expectSame(evaluationFromJsonValue(j, "x"), e);
}

TEST(EvaluationJson, NonFiniteNumbersReadAsAbsent) {
  Evaluation e;
  e.status = Evaluation::Status::Done;
  e.objectives = {{"cd", 0.5}};
  e.diagnostics = {{"wall_disturbance", NAN}, {"cells", 10}};
  const Evaluation r = evaluationFromJson(evaluationToJson(e), "x");
  EXPECT_EQ(r.diagnostics.count("wall_disturbance"), 0u);
  EXPECT_EQ(r.diagnostics.at("cells"), 10);
}

// The evaluation.json an OpenFOAM case folder got before the codec was shared (reason and note only when
// set, objectives possibly empty).
TEST(EvaluationJson, OldOpenFoamEvaluationJsonReads) {
  const Evaluation r = evaluationFromJson(R"J({
  "diagnostics": {"blockage": 0.02, "cells": 18234.0, "frontal_area": 0.785},
  "objectives": {"cd": 0.4718},
  "note": "Cd not converged after 800 iterations (spread 3.1% over the last 100)",
  "seconds": 41.2,
  "status": "done",
  "work_dir": "out/sphere.stl.eval"
})J",
                                          "evaluation.json");
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.objectives.at("cd"), 0.4718);
  EXPECT_EQ(r.diagnostics.at("cells"), 18234);
  EXPECT_EQ(r.workDir, "out/sphere.stl.eval");
  EXPECT_NE(r.note.find("not converged"), std::string::npos);
  const Evaluation f = evaluationFromJson(
      R"J({"diagnostics": {}, "objectives": {}, "reason": "mesh: checkMesh failed 1 check(s)", "seconds": 2.0,
          "status": "failed", "work_dir": "w"})J",
      "evaluation.json");
  EXPECT_FALSE(f.ok());
  EXPECT_EQ(f.reason, "mesh: checkMesh failed 1 check(s)");
}

// The result.json of `levelmorph evaluate` (with "evaluator" and "shape") and of a Slurm job (reason and
// note always present, empty when unset).
TEST(EvaluationJson, OldResultJsonReads) {
  const Evaluation cli = evaluationFromJson(
      R"({"diagnostics": {"genus": 0.0, "triangles": 12.0, "watertight": 1.0}, "evaluator": "geometric:volume",
          "objectives": {"volume": 2.0}, "seconds": 0.001, "shape": "b.stl", "status": "done", "work_dir": "b.stl.eval"})",
      "result.json");
  EXPECT_TRUE(cli.ok());
  EXPECT_EQ(cli.objectives.at("volume"), 2);
  const Evaluation slurm = evaluationFromJson(
      R"({"diagnostics": {}, "note": "", "objectives": {"size": 3.0, "seed": 7.0}, "reason": "", "seconds": 1.5,
          "status": "done", "work_dir": "/run/evals/3"})",
      "result.json");
  EXPECT_TRUE(slurm.ok());
  EXPECT_EQ(slurm.objectives.at("seed"), 7);
  EXPECT_TRUE(slurm.note.empty());
  // The fake evaluator of the Slurm tests writes only status and objectives.
  const Evaluation minimal = evaluationFromJson(R"({"status":"done","objectives":{"v":3}})", "result.json");
  EXPECT_TRUE(minimal.ok());
  EXPECT_EQ(minimal.seconds, 0);
}

TEST(EvaluationJson, BadInputIsAnErrorNamingTheField) {
  auto problem = [](const std::string& text) {
    try {
      evaluationFromJson(text, "result.json");
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), "result.json");
      return e.problem();
    }
    return std::string("no error");
  };
  EXPECT_NE(problem("[1,2]").find("status"), std::string::npos);
  EXPECT_NE(problem("{truncated").find("status"), std::string::npos);
  EXPECT_NE(problem(R"({"status": 1})").find("status"), std::string::npos);
  EXPECT_NE(problem(R"({"status": "done", "seconds": "long"})").find("seconds"), std::string::npos);
  EXPECT_NE(problem(R"({"status": "done", "objectives": [1]})").find("objectives"), std::string::npos);
  EXPECT_NE(problem(R"({"status": "done", "objectives": {"cd": "low"}})").find("objectives.cd"), std::string::npos);
  EXPECT_NE(problem(R"({"status": "failed", "reason": 3})").find("reason"), std::string::npos);
}

}  // namespace
}  // namespace lm
