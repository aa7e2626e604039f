// arm_render: offscreen (OSMesa) pictures of a run directory or a scenario.
// The drawing lives in tools/render/*.hpp, header-only, so that OSMesa and
// libpng are linked into this program alone (see the Makefile).
#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "armsim/cli.hpp"

#include "../render/arm_scene.hpp"
#include "../render/camera.hpp"
#include "../render/cspace_scene.hpp"
#include "../render/image.hpp"
#include "../render/osmesa_renderer.hpp"
#include "../render/run_data.hpp"
#include "../render/scenario_view.hpp"

namespace fs = std::filesystem;
using armsim::JointVec;
using armsim::kRadPerDeg;
using render::Vec3;

namespace {

// X,Y,Z into *v; an empty string, or what is wrong with s.
std::string read_vec3(const std::string& s, Vec3* v) {
    char c1 = 0, c2 = 0;
    std::istringstream in(s);
    if (!(in >> v->x() >> c1 >> v->y() >> c2 >> v->z()) || c1 != ',' || c2 != ',' || !in.eof())
        return "expected three comma-separated numbers X,Y,Z, got '" + s + "'";
    if (!v->allFinite()) return "values must be finite, got '" + s + "'";
    return "";
}

/** Option @p name taking X,Y,Z; @p set receives the accepted value. */
CLI::Option* vec3_option(CLI::App& app, const std::string& name, std::function<void(const Vec3&)> set,
                         const std::string& help, const std::string& metavar) {
    return app.add_option(name, help)
        ->type_name(metavar)
        ->check(CLI::Validator(
            [](std::string& v) {
                Vec3 x;
                return read_vec3(v, &x);
            },
            ""))
        ->each([set](const std::string& v) {
            Vec3 x;
            read_vec3(v, &x);
            set(x);
        });
}

// WxH, each in [16, 8192]; an empty string, or what is wrong with s.
std::string read_size(const std::string& s, int* w, int* h) {
    const std::string bad = "expected WxH, each an integer in [16, 8192], got '" + s + "'";
    const auto x = s.find('x');
    if (x == std::string::npos) return bad;
    const std::string part[2] = {s.substr(0, x), s.substr(x + 1)};
    int* out[2] = {w, h};
    for (int i = 0; i < 2; ++i) {
        char* end = nullptr;
        const long v = std::strtol(part[i].c_str(), &end, 10);
        if (part[i].empty() || *end || v < 16 || v > 8192) return bad;
        *out[i] = static_cast<int>(v);
    }
    return "";
}

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : s) {
        if (c == sep) {
            out.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(cur);
    return out;
}

std::string subst_view(const std::string& pattern, const std::string& view) {
    std::string out = pattern;
    const auto p = out.find("{view}");
    if (p != std::string::npos) out.replace(p, 6, view);
    return out;
}

struct Options {
    std::string input;
    std::string out = "render.png";
    int width = 1280, height = 720, ss = 3;
    std::vector<std::string> views{"iso"};
    std::optional<render::Camera> custom;
    std::string camera_json;
    std::optional<double> time;
    std::optional<JointVec> pose;
    int ghosts = 0;
    bool planner_view = false;
    bool arm = true, planned = true, executed = true, elbow = true, ground = true, markers = true;
    std::string frames_dir;
    int count = 60;
    std::string cspace_dir;
    bool cspace_zoom = false;
    bool info = false;
    int bench = 0;
};

Options parse_args(int argc, char** argv) {
    namespace cli = armsim::cli;
    Options o;
    std::optional<Vec3> eye, target, up;
    std::optional<double> fov, ortho;
    bool no_arm = false, no_planned = false, no_executed = false, no_elbow = false, no_ground = false,
         no_markers = false;
    CLI::App app{"Offscreen (OSMesa) pictures of a run directory or a scenario.  INPUT is a run directory "
                 "(scenario.json, waypoints.csv, trajectory.csv; see docs/runs.md) or a scenario .json "
                 "file.  Writes PNG files; nothing needs an X server (OSMesa software rendering).",
                 "arm_render"};
    cli::setup(app);
    app.add_option("INPUT", o.input, "run directory or scenario file");
    const char* out = "Output";
    app.add_option("-o,--out", o.out,
                   "PNG to write (default render.png).  With several views FILE must contain {view}, e.g. "
                   "out/{view}.png")
        ->type_name("FILE")
        ->group(out);
    app.add_option("--size", "output size in pixels (default 1280x720)")
        ->type_name("WxH")
        ->group(out)
        ->check(CLI::Validator(
            [](std::string& v) {
                int w, h;
                return read_size(v, &w, &h);
            },
            ""))
        ->each([&o](const std::string& v) { read_size(v, &o.width, &o.height); });
    cli::integer(app, "--ss", [&](long long x) { o.ss = int(x); }, "supersampling per axis, the antialiasing (default 3)",
                 "N", 1, 4)
        ->group(out);
    app.add_option("--camera-json", o.camera_json,
                   "also write the camera (eye, target, matrices) as JSON; may contain {view}")
        ->type_name("FILE")
        ->group(out);
    const char* view = "View";
    app.add_option("--view", "iso, top, side, front, comma separated (default iso)")
        ->type_name("LIST")
        ->group(view)
        ->each([&o](const std::string& v) { o.views = split(v, ','); });
    vec3_option(app, "--eye", [&](const Vec3& v) { eye = v; },
                "a custom camera instead of --view (metres, base frame), with --target", "X,Y,Z")
        ->group(view);
    vec3_option(app, "--target", [&](const Vec3& v) { target = v; }, "the custom camera's target", "X,Y,Z")
        ->group(view);
    vec3_option(app, "--up", [&](const Vec3& v) { up = v; }, "the custom camera's up", "X,Y,Z")->group(view);
    cli::number(app, "--fov", [&](double x) { fov = x; }, "the custom camera's vertical field of view", "DEG",
                {[](double x) { return x > 1 && x < 170; }, "degrees in (1, 170)"})
        ->group(view);
    cli::number(app, "--ortho", [&](double x) { ortho = x; }, "an orthographic custom camera of this visible height",
                "HEIGHT", cli::above(0, "a visible height > 0 (m)"))
        ->group(view);
    const char* content = "Content";
    cli::number(app, "--time", [&](double x) { o.time = x; },
                "arm at simulated time T s (default: end of the run; for a scenario file: the start pose)", "T")
        ->group(content);
    vec3_option(app, "--pose", [&](const Vec3& v) { o.pose = v * kRadPerDeg; },
                "arm at these joint angles (deg), overrides --time", "A,S,E")
        ->group(content);
    cli::integer(app, "--ghosts", [&](long long x) { o.ghosts = int(x); }, "N faint poses spread evenly over the run",
                 "N", 0, 100)
        ->group(content);
    app.add_flag("--planner-view", o.planner_view, "draw the obstacles as the planner saw them (LIDAR points)")
        ->group(content);
    app.add_flag("--no-arm", no_arm, "leave out the arm")->group(content);
    app.add_flag("--no-planned", no_planned, "leave out the planned path")->group(content);
    app.add_flag("--no-executed", no_executed, "leave out the executed path")->group(content);
    app.add_flag("--no-elbow", no_elbow, "leave out the elbow trace")->group(content);
    app.add_flag("--no-ground", no_ground, "leave out the ground")->group(content);
    app.add_flag("--no-markers", no_markers, "leave out the start and goal markers")->group(content);
    const char* frames = "Frame sequence";
    app.add_option("--frames", o.frames_dir,
                   "render --count frames over the run to DIR/frame_NNNN.png, the executed path drawn up to "
                   "each frame's time")
        ->type_name("DIR")
        ->group(frames);
    cli::integer(app, "--count", [&](long long x) { o.count = int(x); }, "number of frames (default 60)", "N", 1, 10000)
        ->group(frames);
    const char* cspace = "C-space";
    app.add_option("--cspace", o.cspace_dir,
                   "render the C-space export in DIR (cspace.json written by arm_cspace) in 3-D instead of the "
                   "arm scene")
        ->type_name("DIR")
        ->group(cspace);
    app.add_flag("--cspace-zoom", o.cspace_zoom, "only the part of the map around the paths")->group(cspace);
    const char* other = "Other";
    app.add_flag("--info", o.info, "print the GL renderer in use to stdout")->group(other);
    cli::integer(app, "--bench", [&](long long x) { o.bench = int(x); },
                 "render the first view N times and print ms per frame", "N", 1, 100000)
        ->group(other);
    cli::parse(app, argc, argv);
    o.arm = !no_arm;
    o.planned = !no_planned;
    o.executed = !no_executed;
    o.elbow = !no_elbow;
    o.ground = !no_ground;
    o.markers = !no_markers;
    auto usage_error = [&app](const std::string& m) { cli::usage_error(app, m); };
    if (eye || target) {
        if (!eye || !target) usage_error("--eye and --target go together");
        render::Camera c;
        c.eye = *eye;
        c.target = *target;
        if (up) c.up = *up;
        if (fov) c.fov_y_deg = *fov;
        if (ortho) {
            c.ortho = true;
            c.ortho_height = *ortho;
        }
        const double d = (c.target - c.eye).norm();
        if (d < 1e-6) usage_error("--eye and --target must differ");
        c.near_m = std::max(0.005, d * 0.02);
        c.far_m = d * 10.0 + 10.0;
        o.custom = c;
        o.views = {"custom"};
    }
    for (const auto& v : o.views)
        if (v != "iso" && v != "top" && v != "side" && v != "front" && v != "custom")
            usage_error("--view: unknown view '" + v + "' (expected iso, top, side or front)");
    if (o.views.size() > 1 && o.out.find("{view}") == std::string::npos && o.frames_dir.empty())
        usage_error("--out must contain {view} when rendering several views");
    if (o.input.empty() && o.cspace_dir.empty() && !o.info) usage_error("missing INPUT");
    return o;
}

/** The scene content of a run directory or a scenario file. */
struct Input {
    render::ScenarioView scenario;
    std::vector<std::vector<JointVec>> plans;
    render::Trajectory traj;
    bool is_run = false;
};

Input load_input(const std::string& path) {
    Input in;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        in.is_run = true;
        const fs::path d(path);
        for (const char* f : {"scenario.json", "waypoints.csv", "trajectory.csv"})
            if (!fs::exists(d / f))
                throw std::runtime_error((d / f).string() + ": missing from the run directory (a run directory "
                                         "holds scenario.json, waypoints.csv and trajectory.csv; see docs/runs.md)");
        in.scenario = render::load_scenario_view((d / "scenario.json").string());
        in.plans = render::read_waypoints((d / "waypoints.csv").string());
        in.traj = render::read_trajectory((d / "trajectory.csv").string());
    } else if (fs::exists(path, ec)) {
        in.scenario = render::load_scenario_view(path);
    } else {
        throw std::runtime_error(path + ": no such run directory or scenario file");
    }
    return in;
}

render::ArmSceneSpec make_spec(const Input& in, const Options& o) {
    render::ArmSceneSpec s;
    s.arm = in.scenario.arm;
    // Obstacles present at the time shown (shapes added by SIL events appear
    // at their time); the planner's view is the initial one.
    double t_shown = 1e300;
    if (!in.traj.empty() && !o.pose && o.time) t_shown = *o.time;
    if (in.traj.empty() && !o.time) t_shown = 0.0;
    s.obstacles = o.planner_view ? in.scenario.planner : in.scenario.truth_at(t_shown);
    s.base_column_radius_m = in.scenario.column_radius_m;
    s.base_column_height_m = in.scenario.column_height_m;
    s.plans = in.plans;
    s.show_arm = o.arm;
    s.show_planned = o.planned;
    s.show_executed = o.executed;
    s.show_elbow = o.elbow;
    s.show_ground = o.ground;
    if (!in.traj.empty()) s.executed = in.traj.meas;
    if (o.pose) {
        s.pose = *o.pose;
    } else if (!in.traj.empty()) {
        s.pose = in.traj.meas[o.time ? in.traj.index_at(*o.time) : in.traj.meas.size() - 1];
    } else if (in.scenario.start_q) {
        s.pose = *in.scenario.start_q;
    } else if (!in.plans.empty() && !in.plans[0].empty()) {
        s.pose = in.plans[0][0];
    }
    if (o.ghosts > 0) {
        const std::vector<JointVec>* src = !in.traj.empty() ? &in.traj.meas : nullptr;
        std::vector<JointVec> dense;
        if (!src && !in.plans.empty()) {
            dense = render::densify_joint_path(in.plans[0], 1.0 * kRadPerDeg);
            src = &dense;
        }
        if (src && src->size() >= 2)
            for (int k = 0; k < o.ghosts; ++k)
                s.ghosts.push_back((*src)[static_cast<size_t>(k) * (src->size() - 1) / std::max(1, o.ghosts - 1)]);
    }
    if (o.markers) {
        s.start_tip = in.scenario.start_tip;
        s.goal_tip = in.scenario.goal_tip;
        if (!in.plans.empty() && !in.plans.front().empty() && !s.start_tip)
            s.start_tip = armsim::forward_kinematics(s.arm, in.plans.front().front()).pf;
        if (!in.plans.empty() && !in.plans.back().empty() && !s.goal_tip)
            s.goal_tip = armsim::forward_kinematics(s.arm, in.plans.back().back()).pf;
    }
    return s;
}

void write_camera_json(const std::string& path, const render::Camera& c, int w, int h,
                       const nlohmann::json& extra = nlohmann::json::object()) {
    auto mat = [](const render::Mat4& m) {
        nlohmann::json rows = nlohmann::json::array();
        for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
        return rows;
    };
    nlohmann::json j = {{"width", w},
                        {"height", h},
                        {"eye", {c.eye.x(), c.eye.y(), c.eye.z()}},
                        {"target", {c.target.x(), c.target.y(), c.target.z()}},
                        {"up", {c.up.x(), c.up.y(), c.up.z()}},
                        {"fov_y_deg", c.fov_y_deg},
                        {"ortho", c.ortho},
                        {"ortho_height", c.ortho_height},
                        {"near", c.near_m},
                        {"far", c.far_m},
                        {"view_matrix", mat(render::view_matrix(c))},
                        {"projection_matrix", mat(render::projection_matrix(c, static_cast<double>(w) / h))}};
    j.update(extra);
    std::ofstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error(path + ": write failed");
}

render::Camera camera_for(const Options& o, const std::string& view, const std::vector<Vec3>& samples,
                          double iso_azimuth_rad) {
    if (view == "custom") return *o.custom;
    return render::named_view(view, samples, static_cast<double>(o.width) / o.height, 0.06, iso_azimuth_rad);
}

int run(const Options& o) {
    render::Renderer r(o.width * o.ss, o.height * o.ss);
    if (o.info) std::cout << "GL_RENDERER " << r.gl_renderer() << "\n";
    if (o.input.empty() && o.cspace_dir.empty()) return 0;

    render::RenderScene scene;
    std::vector<Vec3> samples;
    Input in;
    render::ArmSceneSpec spec;
    render::Bounds bounds;
    double az = -2.17;  // C-space view: from the front-left
    nlohmann::json camera_extra = nlohmann::json::object();
    if (!o.cspace_dir.empty()) {
        const render::CSpaceExport cx = render::read_cspace_export(o.cspace_dir);
        const render::CSpaceRegion reg =
            o.cspace_zoom ? render::cspace_path_region(cx) : render::cspace_full_region(cx);
        scene = render::build_cspace_scene(cx, reg, &samples);
        Vec3 blo, bhi;
        render::cspace_region_box_deg(cx, reg, &blo, &bhi);
        camera_extra = {{"cspace_box_lo_deg", {blo.x(), blo.y(), blo.z()}},
                        {"cspace_box_hi_deg", {bhi.x(), bhi.y(), bhi.z()}},
                        {"cspace_tick_deg", {reg.tick_deg.x(), reg.tick_deg.y(), reg.tick_deg.z()}},
                        {"cspace_world_offset_deg", {reg.offset_deg.x(), reg.offset_deg.y(), reg.offset_deg.z()}},
                        {"cspace_world_scale", {reg.scale.x(), reg.scale.y(), reg.scale.z()}}};
    } else {
        in = load_input(o.input);
        spec = make_spec(in, o);
        bounds = render::scene_bounds(spec);
        scene = render::build_arm_scene(spec, bounds);
        samples = bounds.samples;
        az = bounds.iso_azimuth_rad;
    }
    if (o.info) {
        size_t tris = 0;
        for (const auto& it : scene.items) tris += it.tris.vertex_count() / 3;
        std::cout << "scene " << scene.items.size() << " items, " << tris << " triangles, "
                  << scene.points.pos.size() / 3 << " points\n";
    }

    if (!o.frames_dir.empty()) {
        if (!in.is_run || in.traj.empty())
            throw std::runtime_error(o.input + ": --frames needs a run directory with a trajectory");
        fs::create_directories(o.frames_dir);
        const render::Camera cam = camera_for(o, o.views.front(), samples, az);
        const double t0 = in.traj.t_s.front(), t1 = in.traj.t_s.back();
        for (int k = 0; k < o.count; ++k) {
            const double t = o.count == 1 ? t1 : t0 + (t1 - t0) * k / (o.count - 1);
            const size_t idx = in.traj.index_at(t);
            render::ArmSceneSpec fs_spec = spec;
            fs_spec.pose = in.traj.meas[idx];
            if (!o.planner_view) fs_spec.obstacles = in.scenario.truth_at(t);
            fs_spec.ghosts.clear();
            fs_spec.executed.assign(in.traj.meas.begin(), in.traj.meas.begin() + static_cast<long>(idx) + 1);
            const render::RenderScene fscene = render::build_arm_scene(fs_spec, bounds);
            char name[32];
            std::snprintf(name, sizeof name, "frame_%04d.png", k);
            // Level 1: frames are an intermediate (arm_report turns them into a GIF).
            render::write_png((fs::path(o.frames_dir) / name).string(), r.render(fscene, cam, o.width, o.height, o.ss), 1);
        }
        if (!o.camera_json.empty()) write_camera_json(subst_view(o.camera_json, o.views.front()), cam, o.width, o.height);
        return 0;
    }

    for (const auto& view : o.views) {
        const render::Camera cam = camera_for(o, view, samples, az);
        if (o.bench > 0) {
            r.render(scene, cam, o.width, o.height, o.ss);  // warm-up: shader JIT, buffers
            // Wall time and process CPU time (all llvmpipe threads): on a
            // shared machine the CPU figure is the steadier one.
            timespec c0{}, c1{};
            clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
            const auto t0 = std::chrono::steady_clock::now();
            for (int k = 0; k < o.bench; ++k) r.render(scene, cam, o.width, o.height, o.ss);
            const double ms =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / o.bench;
            clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
            const double cpu_ms =
                ((c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6) / o.bench;
            std::printf("render %dx%d ss%d view %s: %.1f ms/frame wall, %.1f ms CPU, over %d frames (%s)\n",
                        o.width, o.height, o.ss, view.c_str(), ms, cpu_ms, o.bench, r.gl_renderer().c_str());
            return 0;
        }
        const render::Image img = r.render(scene, cam, o.width, o.height, o.ss);
        render::write_png(subst_view(o.out, view), img);
        if (!o.camera_json.empty())
            write_camera_json(subst_view(o.camera_json, view), cam, o.width, o.height, camera_extra);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    const Options o = parse_args(argc, argv);
    try {
        return run(o);
    } catch (const std::exception& e) {
        std::cerr << "arm_render: " << e.what() << "\n";
        return 1;
    }
}
