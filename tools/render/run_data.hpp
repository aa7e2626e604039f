/**
 * @file run_data.hpp
 * @brief Reading the parts of a run directory the renderer draws:
 *        waypoints.csv (the plan or plans sent) and trajectory.csv (the
 *        reference and measured joint angles per control tick).  Format:
 *        the "Run directory contract" (docs/runs.md).
 *
 * Columns are found by name in the header row, so extra columns are allowed;
 * a missing column, a short row or a value that is not a finite number is an
 * error naming the file, the line and the column.
 */
#pragma once

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "armsim/eigen_types.hpp"

namespace render {

/** A CSV file with a header row, read whole. */
struct CsvTable {
    std::string file;
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    std::vector<int> line_of_row;  ///< 1-based line number of each row

    /** Index of column `name`. @throws naming the file and the column. */
    int column(const std::string& name) const {
        for (size_t i = 0; i < header.size(); ++i)
            if (header[i] == name) return static_cast<int>(i);
        throw std::runtime_error(file + ": missing column '" + name + "' in the header row");
    }
    bool has_column(const std::string& name) const {
        for (const auto& h : header)
            if (h == name) return true;
        return false;
    }
    /** Value at (row, col) as a finite double. */
    double number(size_t row, int col) const {
        const std::string& s = rows[row][static_cast<size_t>(col)];
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
            throw std::runtime_error(file + ":" + std::to_string(line_of_row[row]) + ": column '" +
                                     header[static_cast<size_t>(col)] + "': expected a finite number, got '" + s +
                                     "'");
        return v;
    }
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
    std::vector<std::string> out;
    std::string cur;
    for (char ch : line) {
        if (ch == ',') {
            out.push_back(cur);
            cur.clear();
        } else if (ch != '\r') {
            cur += ch;
        }
    }
    out.push_back(cur);
    return out;
}

/** Read a CSV with a header row. @throws naming the file on any problem. */
inline CsvTable read_csv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open (missing from the run directory?)");
    CsvTable t;
    t.file = path;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty() || line == "\r") continue;
        if (t.header.empty()) {
            t.header = split_csv_line(line);
            continue;
        }
        auto cells = split_csv_line(line);
        if (cells.size() != t.header.size())
            throw std::runtime_error(path + ":" + std::to_string(n) + ": expected " +
                                     std::to_string(t.header.size()) + " columns, got " +
                                     std::to_string(cells.size()));
        t.rows.push_back(std::move(cells));
        t.line_of_row.push_back(n);
    }
    if (t.header.empty()) throw std::runtime_error(path + ": empty file (no header row)");
    return t;
}

/** The executed run, angles converted to radians. */
struct Trajectory {
    std::vector<double> t_s;
    std::vector<int> waypoint_index;
    std::vector<armsim::JointVec> ref;
    std::vector<armsim::JointVec> meas;

    bool empty() const { return t_s.empty(); }
    /** Index of the last sample with t_s <= t (0 before the start). */
    size_t index_at(double t) const {
        size_t lo = 0, hi = t_s.size();
        while (hi - lo > 1) {
            const size_t mid = (lo + hi) / 2;
            (t_s[mid] <= t ? lo : hi) = mid;
        }
        return lo;
    }
};

/** trajectory.csv of a run. */
inline Trajectory read_trajectory(const std::string& path) {
    const CsvTable c = read_csv(path);
    const int ct = c.column("t_s"), cw = c.column("waypoint_index");
    const int r[3] = {c.column("ref_alpha_deg"), c.column("ref_sigma_deg"), c.column("ref_eta_deg")};
    const int m[3] = {c.column("meas_alpha_deg"), c.column("meas_sigma_deg"), c.column("meas_eta_deg")};
    Trajectory tr;
    tr.t_s.reserve(c.rows.size());
    for (size_t i = 0; i < c.rows.size(); ++i) {
        tr.t_s.push_back(c.number(i, ct));
        tr.waypoint_index.push_back(static_cast<int>(c.number(i, cw)));
        tr.ref.emplace_back(c.number(i, r[0]) * armsim::kRadPerDeg, c.number(i, r[1]) * armsim::kRadPerDeg,
                            c.number(i, r[2]) * armsim::kRadPerDeg);
        tr.meas.emplace_back(c.number(i, m[0]) * armsim::kRadPerDeg, c.number(i, m[1]) * armsim::kRadPerDeg,
                             c.number(i, m[2]) * armsim::kRadPerDeg);
        if (i > 0 && tr.t_s[i] < tr.t_s[i - 1])
            throw std::runtime_error(path + ":" + std::to_string(c.line_of_row[i]) +
                                     ": column 't_s': time goes backwards");
    }
    return tr;
}

/** waypoints.csv: one plan, or several (plan_id column) in the order sent. */
inline std::vector<std::vector<armsim::JointVec>> read_waypoints(const std::string& path) {
    const CsvTable c = read_csv(path);
    const int ca = c.column("alpha_deg"), cs = c.column("sigma_deg"), ce = c.column("eta_deg");
    const int cp = c.has_column("plan_id") ? c.column("plan_id") : -1;
    std::vector<std::vector<armsim::JointVec>> plans;
    std::map<long, size_t> slot;
    for (size_t i = 0; i < c.rows.size(); ++i) {
        const long id = cp >= 0 ? static_cast<long>(c.number(i, cp)) : 0;
        auto it = slot.find(id);
        if (it == slot.end()) {
            it = slot.emplace(id, plans.size()).first;
            plans.emplace_back();
        }
        plans[it->second].emplace_back(c.number(i, ca) * armsim::kRadPerDeg, c.number(i, cs) * armsim::kRadPerDeg,
                                       c.number(i, ce) * armsim::kRadPerDeg);
    }
    return plans;
}

}  // namespace render
