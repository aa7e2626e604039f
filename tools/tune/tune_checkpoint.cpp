// The tuner's results on disk (armtune/gain_tuner.hpp): cell results as JSON,
// the checkpoint, and the schedule built from the tuned cells.
#include "armtune/gain_tuner.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <stdexcept>

namespace armsim {

// ---- checkpoint -------------------------------------------------------------

nlohmann::json cell_result_to_json(const CellResult& r) {
    nlohmann::json g = nlohmann::json::array();
    for (const auto& j : r.gains) g.push_back({j.kp, j.ki, j.kd});
    return {{"cell", r.cell},           {"gains_q16", g},
            {"genome", r.genome},       {"fitness", r.fitness},
            {"generations", r.generations}, {"evaluations", r.evaluations},
            {"stop", opt_stop_name(r.stop)}, {"warm_from", r.warm_from}};
}

CellResult cell_result_from_json(const nlohmann::json& j, const std::string& where) {
    auto fail = [&](const std::string& f, const std::string& m) { throw std::runtime_error(where + "." + f + ": " + m); };
    if (!j.is_object()) throw std::runtime_error(where + ": expected an object");
    for (const char* k : {"cell", "gains_q16", "genome", "fitness", "generations", "evaluations", "stop", "warm_from"})
        if (!j.contains(k)) fail(k, "missing");
    CellResult r;
    if (!j["cell"].is_number_integer()) fail("cell", "expected an integer");
    r.cell = j["cell"].get<int>();
    const auto& g = j["gains_q16"];
    if (!g.is_array() || g.size() != 3) fail("gains_q16", "expected 3 joints of [kp, ki, kd]");
    for (int q = 0; q < 3; ++q) {
        if (!g[q].is_array() || g[q].size() != 3 || !g[q][0].is_number_integer() || !g[q][1].is_number_integer() ||
            !g[q][2].is_number_integer())
            fail("gains_q16[" + std::to_string(q) + "]", "expected 3 integers");
        r.gains[q] = GainQ16{g[q][0].get<std::int32_t>(), g[q][1].get<std::int32_t>(), g[q][2].get<std::int32_t>()};
    }
    const auto& x = j["genome"];
    if (!x.is_array() || x.size() != 9) fail("genome", "expected 9 numbers");
    for (const auto& v : x) {
        if (!v.is_number()) fail("genome", "expected 9 numbers");
        r.genome.push_back(v.get<double>());
    }
    if (!j["fitness"].is_number()) fail("fitness", "expected a number");
    r.fitness = j["fitness"].get<double>();
    if (!j["generations"].is_number_integer()) fail("generations", "expected an integer");
    r.generations = j["generations"].get<int>();
    if (!j["evaluations"].is_number_integer()) fail("evaluations", "expected an integer");
    r.evaluations = j["evaluations"].get<long>();
    if (!j["warm_from"].is_number_integer()) fail("warm_from", "expected an integer");
    r.warm_from = j["warm_from"].get<int>();
    const std::string stop = j["stop"].is_string() ? j["stop"].get<std::string>() : "";
    bool ok = false;
    for (OptStop s : {OptStop::kMaxGenerations, OptStop::kMaxEvaluations, OptStop::kTargetReached, OptStop::kStalled,
                      OptStop::kInterrupted})
        if (stop == opt_stop_name(s)) {
            r.stop = s;
            ok = true;
        }
    if (!ok) fail("stop", "expected a stop reason, got " + j["stop"].dump());
    return r;
}

void save_checkpoint(const std::string& path, const TuneCheckpoint& c) {
    nlohmann::json j;
    j["format"] = "armsil-tune-checkpoint";
    j["version"] = 1;
    j["settings"] = c.settings.to_json();
    nlohmann::json done = nlohmann::json::array();
    for (const auto& r : c.done) done.push_back(cell_result_to_json(r));
    j["done"] = done;
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
        out << j.dump(1) << "\n";
        if (!out) throw std::runtime_error(tmp + ": write failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot replace the checkpoint");
}

TuneCheckpoint load_checkpoint(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open for reading");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
    if (!j.is_object() || !j.contains("format") || j["format"] != "armsil-tune-checkpoint")
        throw std::runtime_error(path + ": format: expected \"armsil-tune-checkpoint\"");
    if (!j.contains("version") || j["version"] != 1) throw std::runtime_error(path + ": version: expected 1");
    if (!j.contains("settings")) throw std::runtime_error(path + ": settings: missing");
    if (!j.contains("done") || !j["done"].is_array()) throw std::runtime_error(path + ": done: expected an array");
    TuneCheckpoint c;
    c.settings = TuneSettings::from_json(j["settings"], path);
    std::set<int> seen;
    for (std::size_t i = 0; i < j["done"].size(); ++i) {
        c.done.push_back(cell_result_from_json(j["done"][i], path + ": done[" + std::to_string(i) + "]"));
        if (!seen.insert(c.done.back().cell).second)
            throw std::runtime_error(path + ": done[" + std::to_string(i) + "].cell: cell " +
                                     std::to_string(c.done.back().cell) + " appears twice");
    }
    return c;
}

GainSchedule schedule_from_results(const CellGrid& g, const std::vector<CellResult>& results,
                                   const nlohmann::json& meta) {
    // Breakpoints at the cell centres; an axis of one cell gets a second,
    // identical breakpoint (the firmware needs two).
    const int ns = std::max(2, g.n_sigma), ne = std::max(2, g.n_eta);
    GainSchedule s = make_schedule(ns, g.sigma_centre_deg(0), g.spacing_deg, ne, g.eta_centre_deg(0), g.spacing_deg);
    s.meta = meta;
    std::vector<char> have(std::size_t(g.count()), 0);
    for (const auto& r : results) {
        if (r.cell < 0 || r.cell >= g.count())
            throw std::invalid_argument("schedule_from_results: cell " + std::to_string(r.cell) + " outside the grid");
        have[std::size_t(r.cell)] = 1;
    }
    for (int c = 0; c < g.count(); ++c)
        if (!have[std::size_t(c)])
            throw std::invalid_argument("schedule_from_results: cell " + std::to_string(c) + " was not tuned");
    for (const auto& r : results) {
        const int is = r.cell / g.n_eta, ie = r.cell % g.n_eta;
        for (int a = is; a < (g.n_sigma == 1 ? 2 : is + 1); ++a)
            for (int b = ie; b < (g.n_eta == 1 ? 2 : ie + 1); ++b) {
                SchedulePoint& p = s.at(a, b);
                p.gains = r.gains;
                p.fitness = r.fitness;
                p.generations = r.generations;
                p.evaluations = r.evaluations;
                p.stop = opt_stop_name(r.stop);
                p.warm_from = r.warm_from;
            }
    }
    return s;
}

}  // namespace armsim
