/**
 * @file campaign.hpp
 * @brief Monte-Carlo SIL campaigns: one seeded random scene, planned, run in
 *        the single-process SIL and judged by the independent collision
 *        check; the records of many scenes summarised into a verdict.
 *
 * The MPI driver (tools/apps/arm_campaign.cpp) deals scenes to ranks and
 * gathers records; everything here is rank-agnostic.  A scene's record
 * depends on (seed, index, options) only, so a campaign's result files are
 * the same bytes whatever the rank count.  Wall-clock figures (plan time,
 * wall time, real-time factor) are kept apart in a SceneTiming so that the
 * compared files hold none.  File layout and fields: docs/campaigns.md.
 */
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/plant.hpp"
#include "armsim/random_scene.hpp"

namespace armcampaign {

/** How every scene of a campaign is made and run. */
struct CampaignOptions {
    uint64_t seed = 7;                    ///< campaign seed (scene i = random_scene(seed, i))
    armsim::RandomSceneOptions scene;     ///< obstacle counts and sizes
    double plant_substep_s = 1e-4;        ///< plant RK4 substep (s)
    armsim::Integrator plant_integrator = armsim::Integrator::kFixed;  ///< plant.hpp
    /// Scenes whose planner is bypassed: the plan drives the arm straight into
    /// the deepest-colliding configuration of a coarse grid (tests, drills).
    std::set<uint64_t> inject_bad_plan;
};

/** A scene's wall-clock figures (not deterministic; timings.jsonl). */
struct SceneTiming {
    uint64_t index = 0;
    double plan_time_ms = 0.0;   ///< initial map + plan time
    double wall_time_s = 0.0;    ///< SIL tick loop wall time
    double real_time_factor = 0.0;
};

/** One scene's outcome. */
struct SceneOutcome {
    nlohmann::json record;   ///< deterministic fields (results.jsonl line); see docs/campaigns.md
    SceneTiming timing;
};

/**
 * Make, plan, run and judge scene @p index.  Never throws for a scene that
 * cannot be made or run: the record then has status "scene_error" or
 * "error" and the reason in "error".  With @p run_dir the run directory
 * (docs/runs.md) is written there too (a failing run's report, on demand).
 */
SceneOutcome run_scene(const CampaignOptions& opt, uint64_t index, const std::string& run_dir = "");

/** The scene's scenario document (what run_scene runs; `arm_sil` can re-run it). */
nlohmann::json scene_document(const CampaignOptions& opt, uint64_t index);

/** The campaign settings as JSON (recorded in campaign.json; checked on --resume). */
nlohmann::json options_json(const CampaignOptions& opt, uint64_t scenes);

/** The inverse of options_json (for --render-run and --resume). @throws nlohmann::json::exception. */
CampaignOptions options_from_json(const nlohmann::json& j);

/** Record line <-> JSON text (one line, no trailing newline). */
std::string record_line(const nlohmann::json& record);
std::string timing_line(const SceneTiming& t);
SceneTiming timing_from_json(const nlohmann::json& j);

/**
 * The verdict: counts and quantiles of the records (sorted by index, one per
 * scene).  Deterministic: only the records' fields go in.
 */
nlohmann::json summarise(const nlohmann::json& settings, const std::vector<nlohmann::json>& records);

/** Quantiles of the wall-clock figures (timings.json). */
nlohmann::json summarise_timings(const std::vector<SceneTiming>& timings);

/** Indices of the failing runs (collision, not reached goal, error), ascending. */
std::vector<uint64_t> failing_runs(const std::vector<nlohmann::json>& records);

/** Quantiles p in [0,1] of @p v (linear interpolation; empty -> null). */
nlohmann::json quantiles(std::vector<double> v);

}  // namespace armcampaign
