// Obstacle loaders.  Validation is complete before anything is returned, and
// every message carries file, field and the offending value, because a
// scenario typo that silently moved an obstacle would make every downstream
// "no collision" certificate meaningless.
#include "armsim/obstacle_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "armsim/lidar.hpp"

namespace armsim {

namespace {

using nlohmann::json;

std::string fmt_num(double v) {
    std::ostringstream os;
    os.precision(15);
    os << v;
    return os.str();
}

std::string show(const json& j) {
    std::string s = j.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

const char* kind_of(const json& j) {
    switch (j.type()) {
        case json::value_t::null: return "null";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::string: return "a string";
        case json::value_t::array: return "an array";
        case json::value_t::object: return "an object";
        case json::value_t::binary: return "binary data";
        case json::value_t::discarded: return "nothing";
        default: return "a number";
    }
}

/** Error context: the scenario file and the JSON path being parsed. */
struct Ctx {
    const std::string& file;

    [[noreturn]] void fail(const std::string& path, const std::string& why) const {
        throw std::runtime_error(file + ": " + path + ": " + why);
    }

    double number(const json& j, const std::string& path) const {
        if (!j.is_number()) fail(path, std::string("must be a number, got ") + kind_of(j) + " " + show(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) fail(path, "must be finite, got " + fmt_num(v));
        return v;
    }

    Vec3 vec3(const json& j, const std::string& path) const {
        if (!j.is_array() || j.size() != 3) {
            fail(path, std::string("must be an array of 3 numbers [x, y, z], got ") + show(j));
        }
        Vec3 v;
        for (int k = 0; k < 3; ++k) v[k] = number(j[k], path + "[" + std::to_string(k) + "]");
        return v;
    }

    const json& field(const json& obj, const std::string& path, const char* key) const {
        const auto it = obj.find(key);
        if (it == obj.end()) fail(path + "." + key, "missing (required)");
        return *it;
    }

    void only_keys(const json& obj, const std::string& path, const std::set<std::string>& allowed,
                   const std::string& what) const {
        for (const auto& kv : obj.items()) {
            if (allowed.count(kv.key())) continue;
            std::string list;
            for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
            fail(path + "." + kv.key(), "unknown field for " + what + " (expected: " + list + ")");
        }
    }
};

std::string idx(const std::string& base, size_t i) { return base + "[" + std::to_string(i) + "]"; }

// One parsed element of the array: its shapes (or, for points elements,
// explicit points) and, for a lidar element, what to sample.
struct Element {
    std::string type;
    ObstacleSet shapes;
    bool is_lidar = false;
    std::vector<size_t> of;
    bool of_all = false;
    LidarOptions lidar;
    bool keep_shapes = false;
};

Mesh parse_mesh(const Ctx& c, const json& e, const std::string& path, const std::string& base_dir) {
    const bool has_obj = e.contains("obj"), has_corners = e.contains("corners");
    if (has_obj == has_corners) c.fail(path, "a mesh needs exactly one of \"obj\" or \"corners\"");
    Mesh m;
    if (has_obj) {
        const json& o = e["obj"];
        if (!o.is_string() || o.get<std::string>().empty()) {
            c.fail(path + ".obj", std::string("must be a non-empty file path string, got ") + show(o));
        }
        std::filesystem::path p(o.get<std::string>());
        if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
        try {
            m = load_obj(p.string());
        } catch (const std::runtime_error& err) {
            c.fail(path + ".obj", std::string("cannot load mesh: ") + err.what());
        }
    } else {
        const json& rows = e["corners"];
        const std::string rp = path + ".corners";
        if (!rows.is_array() || rows.empty()) {
            c.fail(rp, "must be a non-empty array of rows of 9 numbers (thesis eq. 6.6), got " + show(rows));
        }
        for (size_t i = 0; i < rows.size(); ++i) {
            const json& r = rows[i];
            const std::string ip = idx(rp, i);
            if (!r.is_array() || r.size() != 9) {
                c.fail(ip, "must be a row of 9 numbers [xa,ya,za, xb,yb,zb, xc,yc,zc], got " + show(r));
            }
            double v[9];
            for (size_t k = 0; k < 9; ++k) v[k] = c.number(r[k], idx(ip, k));
            m.triangles.push_back({Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]), Vec3(v[6], v[7], v[8])});
        }
    }
    double scale = 1.0;
    Vec3 offset = Vec3::Zero();
    if (e.contains("scale")) {
        scale = c.number(e["scale"], path + ".scale");
        if (!(scale > 0.0)) c.fail(path + ".scale", "must be > 0, got " + fmt_num(scale));
    }
    if (e.contains("offset")) offset = c.vec3(e["offset"], path + ".offset");
    for (Triangle& t : m.triangles) {
        t.a = scale * t.a + offset;
        t.b = scale * t.b + offset;
        t.c = scale * t.c + offset;
    }
    return m;
}

void parse_lidar(const Ctx& c, const json& l, const std::string& path, size_t n_elements, Element& el) {
    if (!l.is_object()) c.fail(path, std::string("must be an object, got ") + show(l));
    c.only_keys(l, path, {"of", "spacing_m", "noise_m", "seed", "sensor", "keep_shapes"}, "a lidar scan");
    el.is_lidar = true;
    const json& of = c.field(l, path, "of");
    const std::string op = path + ".of";
    auto add_index = [&](const json& j, const std::string& p) {
        if (!j.is_number_integer()) c.fail(p, "must be an element index (integer) or \"all\", got " + show(j));
        const long long k = j.get<long long>();
        if (k < 0 || static_cast<unsigned long long>(k) >= n_elements) {
            c.fail(p, "index " + std::to_string(k) + " out of range (the array has " +
                          std::to_string(n_elements) + " elements)");
        }
        el.of.push_back(static_cast<size_t>(k));
    };
    if (of.is_string()) {
        if (of.get<std::string>() != "all") c.fail(op, "must be \"all\", an index or an array of indices, got " + show(of));
        el.of_all = true;  // resolved once every element's type is known
    } else if (of.is_array()) {
        if (of.empty()) c.fail(op, "must name at least one element");
        for (size_t i = 0; i < of.size(); ++i) add_index(of[i], idx(op, i));
    } else {
        add_index(of, op);
    }
    if (l.contains("spacing_m")) {
        el.lidar.spacing_m = c.number(l["spacing_m"], path + ".spacing_m");
        if (!(el.lidar.spacing_m > 0.0)) c.fail(path + ".spacing_m", "must be > 0, got " + fmt_num(el.lidar.spacing_m));
    }
    if (l.contains("noise_m")) {
        el.lidar.range_noise_sd_m = c.number(l["noise_m"], path + ".noise_m");
        if (!(el.lidar.range_noise_sd_m >= 0.0)) {
            c.fail(path + ".noise_m", "must be >= 0, got " + fmt_num(el.lidar.range_noise_sd_m));
        }
    }
    if (l.contains("seed")) {
        const json& s = l["seed"];
        if (!s.is_number_unsigned() && !(s.is_number_integer() && s.get<long long>() >= 0)) {
            c.fail(path + ".seed", "must be a non-negative integer, got " + show(s));
        }
        el.lidar.seed = s.get<std::uint64_t>();
    }
    if (l.contains("sensor")) el.lidar.sensor = c.vec3(l["sensor"], path + ".sensor");
    if (l.contains("keep_shapes")) {
        if (!l["keep_shapes"].is_boolean()) c.fail(path + ".keep_shapes", "must be true or false, got " + show(l["keep_shapes"]));
        el.keep_shapes = l["keep_shapes"].get<bool>();
    }
}

void append(ObstacleSet& to, const ObstacleSet& from) {
    to.spheres.insert(to.spheres.end(), from.spheres.begin(), from.spheres.end());
    to.boxes.insert(to.boxes.end(), from.boxes.begin(), from.boxes.end());
    to.meshes.insert(to.meshes.end(), from.meshes.begin(), from.meshes.end());
    to.points.insert(to.points.end(), from.points.begin(), from.points.end());
}

}  // namespace

ObstacleScene obstacle_scene_from_json(const json& arr, const std::string& file, const std::string& base_dir) {
    const Ctx c{file};
    if (!arr.is_array()) c.fail("obstacles", std::string("must be an array of obstacle objects, got ") + kind_of(arr));
    std::vector<Element> els(arr.size());
    for (size_t i = 0; i < arr.size(); ++i) {
        const json& e = arr[i];
        const std::string path = idx("obstacles", i);
        if (!e.is_object()) c.fail(path, std::string("must be an object with a \"type\", got ") + show(e));
        const json& tj = c.field(e, path, "type");
        if (!tj.is_string()) c.fail(path + ".type", "must be a string, got " + show(tj));
        const std::string type = tj.get<std::string>();
        if (e.contains("name") && !e["name"].is_string()) c.fail(path + ".name", "must be a string, got " + show(e["name"]));
        Element& el = els[i];
        el.type = type;
        if (type == "sphere") {
            c.only_keys(e, path, {"type", "name", "centre", "radius"}, "a sphere");
            Sphere s;
            s.centre = c.vec3(c.field(e, path, "centre"), path + ".centre");
            s.radius = c.number(c.field(e, path, "radius"), path + ".radius");
            if (!(s.radius > 0.0)) c.fail(path + ".radius", "must be > 0, got " + fmt_num(s.radius));
            el.shapes.spheres.push_back(s);
        } else if (type == "box") {
            c.only_keys(e, path, {"type", "name", "min", "max"}, "a box");
            Box b;
            b.lo = c.vec3(c.field(e, path, "min"), path + ".min");
            b.hi = c.vec3(c.field(e, path, "max"), path + ".max");
            static const char* const axis[3] = {"x", "y", "z"};
            for (int k = 0; k < 3; ++k) {
                if (b.lo[k] > b.hi[k]) {
                    c.fail(path + ".min[" + std::to_string(k) + "]",
                           std::string("must be <= max[") + std::to_string(k) + "] (" + axis[k] + "), got min " +
                               fmt_num(b.lo[k]) + " > max " + fmt_num(b.hi[k]));
                }
            }
            el.shapes.boxes.push_back(b);
        } else if (type == "mesh") {
            c.only_keys(e, path, {"type", "name", "obj", "corners", "scale", "offset"}, "a mesh");
            el.shapes.meshes.push_back(parse_mesh(c, e, path, base_dir));
        } else if (type == "points") {
            c.only_keys(e, path, {"type", "name", "points", "lidar"}, "a point cloud");
            const bool has_pts = e.contains("points"), has_lidar = e.contains("lidar");
            if (has_pts == has_lidar) c.fail(path, "a point cloud needs exactly one of \"points\" or \"lidar\"");
            if (has_pts) {
                const json& pts = e["points"];
                if (!pts.is_array() || pts.empty()) {
                    c.fail(path + ".points", "must be a non-empty array of [x, y, z], got " + show(pts));
                }
                for (size_t k = 0; k < pts.size(); ++k) {
                    el.shapes.points.push_back(c.vec3(pts[k], idx(path + ".points", k)));
                }
            } else {
                parse_lidar(c, e["lidar"], path + ".lidar", arr.size(), el);
            }
        } else {
            c.fail(path + ".type", "unknown obstacle type \"" + type + "\" (expected sphere, box, mesh or points)");
        }
    }

    std::vector<bool> replaced(els.size(), false);
    ObstacleSet lidar_points;
    for (size_t i = 0; i < els.size(); ++i) {
        Element& el = els[i];
        if (!el.is_lidar) continue;
        const std::string path = idx("obstacles", i) + ".lidar.of";
        if (el.of_all) {
            for (size_t k = 0; k < els.size(); ++k) {
                if (els[k].type != "points") el.of.push_back(k);
            }
            if (el.of.empty()) c.fail(path, "\"all\" matched no shape (the array has no sphere, box or mesh)");
        }
        ObstacleSet target;
        for (size_t k : el.of) {
            if (els[k].type == "points") {
                c.fail(path, "element " + std::to_string(k) + " is a point cloud; a LIDAR scans spheres, boxes and meshes");
            }
            append(target, els[k].shapes);
            if (!el.keep_shapes) replaced[k] = true;
        }
        try {
            const std::vector<Vec3> pts = lidar_sample(target, el.lidar);
            lidar_points.points.insert(lidar_points.points.end(), pts.begin(), pts.end());
        } catch (const std::invalid_argument& err) {
            c.fail(idx("obstacles", i) + ".lidar", err.what());
        }
    }

    ObstacleScene scene;
    for (size_t i = 0; i < els.size(); ++i) {
        append(scene.truth, els[i].shapes);
        if (!replaced[i]) append(scene.planner, els[i].shapes);
    }
    append(scene.planner, lidar_points);
    return scene;
}

ObstacleSet obstacles_from_json(const json& arr, const std::string& file, const std::string& base_dir) {
    return obstacle_scene_from_json(arr, file, base_dir).planner;
}

namespace {

[[noreturn]] void obj_fail(const std::string& path, long line, const std::string& why) {
    throw std::runtime_error(path + ":" + std::to_string(line) + ": " + why);
}

bool parse_double(const std::string& tok, double& out) {
    errno = 0;
    char* end = nullptr;
    out = std::strtod(tok.c_str(), &end);
    return end != tok.c_str() && *end == '\0';
}

bool parse_long(const std::string& tok, long& out) {
    if (tok.empty()) return false;
    errno = 0;
    char* end = nullptr;
    out = std::strtol(tok.c_str(), &end, 10);
    return *end == '\0' && errno != ERANGE;
}

}  // namespace

Mesh load_obj(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open file");
    static const std::set<std::string> ignored{"vt", "vn", "vp", "g", "o", "s", "usemtl", "mtllib", "l", "p"};

    struct Face {
        long line;
        std::vector<long> v;  // 0-based once resolved; positive refs checked at the end
    };
    std::vector<Vec3> verts;
    std::vector<Face> faces;
    std::string raw;
    long lineno = 0;
    while (std::getline(in, raw)) {
        ++lineno;
        const long start_line = lineno;
        // A trailing backslash continues the statement on the next line.
        while (!raw.empty() && (raw.back() == '\\' || raw.back() == '\r')) {
            if (raw.back() == '\r') {
                raw.pop_back();
                continue;
            }
            raw.pop_back();
            std::string next;
            if (!std::getline(in, next)) break;
            ++lineno;
            raw += " " + next;
        }
        const auto hash = raw.find('#');
        if (hash != std::string::npos) raw.erase(hash);
        std::istringstream ls(raw);
        std::string kw;
        if (!(ls >> kw)) continue;
        std::vector<std::string> toks;
        for (std::string t; ls >> t;) toks.push_back(t);

        if (kw == "v") {
            if (toks.size() < 3 || toks.size() > 7) {
                obj_fail(path, start_line, "vertex needs 3 coordinates (optionally w or r g b), got " +
                                               std::to_string(toks.size()) + " values");
            }
            Vec3 p;
            for (size_t k = 0; k < toks.size(); ++k) {
                double x;
                if (!parse_double(toks[k], x)) obj_fail(path, start_line, "vertex value '" + toks[k] + "' is not a number");
                if (!std::isfinite(x)) obj_fail(path, start_line, "vertex value '" + toks[k] + "' is not finite");
                if (k < 3) p[static_cast<int>(k)] = x;
            }
            verts.push_back(p);
        } else if (kw == "f") {
            if (toks.size() < 3) {
                obj_fail(path, start_line, "face needs at least 3 vertices, got " + std::to_string(toks.size()));
            }
            Face f{start_line, {}};
            for (const std::string& t : toks) {
                // i, i/t, i//n or i/t/n: only the vertex index matters here, but
                // the other parts must still be integers when present.
                std::vector<std::string> parts;
                std::string part;
                std::istringstream ps(t);
                while (std::getline(ps, part, '/')) parts.push_back(part);
                if (!t.empty() && t.back() == '/') parts.push_back("");
                long vi = 0;
                if (parts.empty() || parts.size() > 3 || !parse_long(parts[0], vi)) {
                    obj_fail(path, start_line, "face vertex '" + t + "' is not of the form i, i/t, i//n or i/t/n");
                }
                for (size_t k = 1; k < parts.size(); ++k) {
                    long dummy;
                    if (!parts[k].empty() && !parse_long(parts[k], dummy)) {
                        obj_fail(path, start_line, "face vertex '" + t + "' has a non-integer texture/normal index");
                    }
                }
                if (vi == 0) obj_fail(path, start_line, "vertex index 0 is invalid (OBJ indices start at 1)");
                if (vi < 0) {
                    // Relative to the vertices defined so far: -1 is the latest.
                    const long abs_i = static_cast<long>(verts.size()) + vi;
                    if (abs_i < 0) {
                        obj_fail(path, start_line, "vertex index " + std::to_string(vi) + " reaches before the first vertex (" +
                                                       std::to_string(verts.size()) + " defined so far)");
                    }
                    f.v.push_back(abs_i);
                } else {
                    f.v.push_back(vi - 1);
                }
            }
            faces.push_back(std::move(f));
        } else if (!ignored.count(kw)) {
            obj_fail(path, start_line, "unsupported statement '" + kw + "'");
        }
    }
    if (in.bad()) throw std::runtime_error(path + ": read error");
    if (faces.empty()) throw std::runtime_error(path + ": no faces (an obstacle mesh needs at least one triangle)");
    Mesh m;
    for (const Face& f : faces) {
        for (long vi : f.v) {
            if (vi >= static_cast<long>(verts.size())) {
                obj_fail(path, f.line, "vertex index " + std::to_string(vi + 1) + " out of range (" +
                                           std::to_string(verts.size()) + " vertices in the file)");
            }
        }
        for (size_t k = 1; k + 1 < f.v.size(); ++k) {
            m.triangles.push_back({verts[static_cast<size_t>(f.v[0])], verts[static_cast<size_t>(f.v[k])],
                                   verts[static_cast<size_t>(f.v[k + 1])]});
        }
    }
    return m;
}

Mesh mesh_from_corners(const std::vector<std::array<double, 9>>& rows) {
    if (rows.empty()) throw std::runtime_error("corners: empty (a mesh needs at least one row of 9 numbers)");
    Mesh m;
    m.triangles.reserve(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
        const auto& r = rows[i];
        for (size_t k = 0; k < 9; ++k) {
            if (!std::isfinite(r[k])) {
                throw std::runtime_error("corners row " + std::to_string(i) + ": non-finite value " +
                                         fmt_num(r[k]) + " in column " + std::to_string(k));
            }
        }
        m.triangles.push_back({Vec3(r[0], r[1], r[2]), Vec3(r[3], r[4], r[5]), Vec3(r[6], r[7], r[8])});
    }
    return m;
}

}  // namespace armsim
