#include "armsim/sil_protocol.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace armsim::sil {

namespace {
int32_t saturate_q16(double v) {
    if (!(v == v)) return 0;  // NaN: the wire has no NaN; callers validate before
    if (v >= static_cast<double>(std::numeric_limits<int32_t>::max())) {
        return std::numeric_limits<int32_t>::max();
    }
    if (v <= static_cast<double>(std::numeric_limits<int32_t>::min())) {
        return std::numeric_limits<int32_t>::min();
    }
    return static_cast<int32_t>(v);
}
}  // namespace

int32_t to_q16_floor(double x) { return saturate_q16(std::floor(x * kQ16One)); }

int32_t to_q16(double x) { return saturate_q16(std::nearbyint(x * kQ16One)); }

void joints_to_q16(const JointVec& q, int32_t out[3]) {
    for (int j = 0; j < 3; ++j) out[j] = to_q16(q[j]);
}

JointVec joints_from_q16(const int32_t in[3]) {
    return JointVec(from_q16(in[0]), from_q16(in[1]), from_q16(in[2]));
}

armsil::obstacles_t obstacles_to_msg(const ObstacleSet& obs, int32_t revision, int64_t utime) {
    armsil::obstacles_t m;
    m.utime = utime;
    m.revision = revision;
    for (const auto& s : obs.spheres) {
        m.spheres.push_back({s.centre.x(), s.centre.y(), s.centre.z(), s.radius});
    }
    for (const auto& b : obs.boxes) {
        m.boxes.push_back({b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(), b.hi.y(), b.hi.z()});
    }
    for (const auto& mesh : obs.meshes) {
        for (const auto& t : mesh.triangles) {
            m.triangles.push_back({t.a.x(), t.a.y(), t.a.z(), t.b.x(), t.b.y(), t.b.z(), t.c.x(),
                                   t.c.y(), t.c.z()});
        }
    }
    for (const auto& p : obs.points) m.points.push_back({p.x(), p.y(), p.z()});
    m.n_spheres = static_cast<int32_t>(m.spheres.size());
    m.n_boxes = static_cast<int32_t>(m.boxes.size());
    m.n_triangles = static_cast<int32_t>(m.triangles.size());
    m.n_points = static_cast<int32_t>(m.points.size());
    return m;
}

namespace {

// The fixed part of obstacles_t after the fingerprint: utime, revision; then
// four (int32 count, count x K doubles) arrays.
constexpr size_t kObstaclesHeadBytes = LCM_WIRE_FINGERPRINT_BYTES + 8 + 4;
constexpr int kObstacleArrayWidths[4] = {4, 6, 9, 3};

bool all_within(const double* v, int n, double bound) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i]) || std::fabs(v[i]) > bound) return false;
    return true;
}

}  // namespace

namespace {

// Walks the four (int32 count, count x K doubles) arrays of an obstacles_t
// that start at byte `at`, checking each count against the bytes that are
// there (before any decoder allocates); returns "" and the end in *at.
std::string check_obstacle_arrays(const uint8_t* b, size_t size, size_t* at) {
    for (int width : kObstacleArrayWidths) {
        if (size - *at < 4) return "truncated";
        const auto n = static_cast<int32_t>(lcm_wire_be32(b + *at));
        *at += 4;
        const size_t bytes = static_cast<size_t>(n) * 8u * static_cast<size_t>(width);
        if (n < 0 || bytes / (8u * static_cast<size_t>(width)) != static_cast<size_t>(n) ||
            bytes > size - *at)
            return "array count " + std::to_string(n) + " does not fit the message";
        *at += bytes;
    }
    return "";
}

// The value checks of decode_obstacles (revision aside).
std::string check_obstacle_values(const armsil::obstacles_t& m) {
    for (const auto& sp : m.spheres) {
        if (!all_within(sp.data(), 4, kMaxObstacleCoordM)) return "a sphere value is not finite or out of range";
        if (!(sp[3] > 0.0)) return "a sphere radius is not > 0";
    }
    for (const auto& bx : m.boxes) {
        if (!all_within(bx.data(), 6, kMaxObstacleCoordM)) return "a box value is not finite or out of range";
        if (!(bx[0] <= bx[3] && bx[1] <= bx[4] && bx[2] <= bx[5])) return "a box has min > max";
    }
    for (const auto& t : m.triangles)
        if (!all_within(t.data(), 9, kMaxObstacleCoordM)) return "a triangle corner is not finite or out of range";
    for (const auto& p : m.points)
        if (!all_within(p.data(), 3, kMaxObstacleCoordM)) return "a point is not finite or out of range";
    return "";
}

}  // namespace

std::string decode_obstacles(const void* data, size_t size, armsil::obstacles_t* out) {
    const auto* b = static_cast<const uint8_t*>(data);
    if (size < kObstaclesHeadBytes || lcm_wire_be64(b) != armsil::obstacles_t::getHash())
        return "not an obstacles_t";
    size_t at = kObstaclesHeadBytes;
    if (std::string e = check_obstacle_arrays(b, size, &at); !e.empty()) return e;
    // The authentication tail (auth_seq, auth_mac: armfw/msg_auth.h) ends
    // every command message after its arrays.
    if (size - at != MSG_AUTH_TAIL_BYTES) return "bytes after the message";
    if (!decode(data, size, out)) return "undecodable";
    if (out->revision <= 0) return "revision " + std::to_string(out->revision) + " is not > 0";
    return check_obstacle_values(*out);
}

std::string decode_plan_request(const void* data, size_t size, armsil::plan_request_t* out) {
    // fingerprint, utime, request_id, start_kind, start_deg[3], goal_kind,
    // goal[3]; then the nested obstacles_t (no fingerprint: utime, revision,
    // its arrays, its own tail), then the request's tail.
    constexpr size_t kHead = LCM_WIRE_FINGERPRINT_BYTES + 8 + 4 + 1 + 24 + 1 + 24;
    const auto* b = static_cast<const uint8_t*>(data);
    if (size < kHead + 12 || lcm_wire_be64(b) != armsil::plan_request_t::getHash())
        return "not a plan_request_t";
    size_t at = kHead + 12;
    if (std::string e = check_obstacle_arrays(b, size, &at); !e.empty()) return "obstacles: " + e;
    if (size - at != 2 * MSG_AUTH_TAIL_BYTES) return "bytes after the message";
    if (!decode(data, size, out)) return "undecodable";
    if (out->request_id <= 0) return "request_id " + std::to_string(out->request_id) + " is not > 0";
    if (out->start_kind != armsil::plan_request_t::START_JOINTS &&
        out->start_kind != armsil::plan_request_t::START_MEASURED)
        return "start_kind " + std::to_string(out->start_kind) + " is neither START_JOINTS (0) nor START_MEASURED (1)";
    if (out->goal_kind != armsil::plan_request_t::GOAL_JOINTS &&
        out->goal_kind != armsil::plan_request_t::GOAL_POSITION)
        return "goal_kind " + std::to_string(out->goal_kind) + " is neither GOAL_JOINTS (0) nor GOAL_POSITION (1)";
    for (int j = 0; j < 3; ++j) {
        if (!std::isfinite(out->start_deg[j]) || std::fabs(out->start_deg[j]) > 360.0)
            return "start_deg[" + std::to_string(j) + "] is not finite or beyond +-360";
        if (!std::isfinite(out->goal[j]) || std::fabs(out->goal[j]) > 360.0)
            return "goal[" + std::to_string(j) + "] is not finite or beyond +-360";
    }
    if (std::string e = check_obstacle_values(out->obstacles); !e.empty()) return "obstacles: " + e;
    return "";
}

ObstacleSet obstacles_from_msg(const armsil::obstacles_t& m) {
    ObstacleSet o;
    for (const auto& s : m.spheres) o.spheres.push_back(Sphere{Vec3(s[0], s[1], s[2]), s[3]});
    for (const auto& b : m.boxes) o.boxes.push_back(Box{Vec3(b[0], b[1], b[2]), Vec3(b[3], b[4], b[5])});
    if (!m.triangles.empty()) {
        Mesh mesh;
        for (const auto& t : m.triangles) {
            mesh.triangles.push_back(
                Triangle{Vec3(t[0], t[1], t[2]), Vec3(t[3], t[4], t[5]), Vec3(t[6], t[7], t[8])});
        }
        o.meshes.push_back(std::move(mesh));
    }
    for (const auto& p : m.points) o.points.emplace_back(p[0], p[1], p[2]);
    return o;
}

armsil::plan_request_t plan_request_msg(const std::optional<JointVec>& start_rad, const Endpoint& goal,
                                        const ObstacleSet& obs, int32_t request_id, int64_t utime) {
    armsil::plan_request_t m;
    m.utime = utime;
    m.request_id = request_id;
    m.start_kind = start_rad ? armsil::plan_request_t::START_JOINTS : armsil::plan_request_t::START_MEASURED;
    for (int j = 0; j < 3; ++j) m.start_deg[j] = start_rad ? (*start_rad)[j] * kDegPerRad : 0.0;
    m.goal_kind = goal.is_position ? armsil::plan_request_t::GOAL_POSITION : armsil::plan_request_t::GOAL_JOINTS;
    for (int j = 0; j < 3; ++j) m.goal[j] = goal.is_position ? goal.p[j] : goal.q[j] * kDegPerRad;
    m.obstacles = obstacles_to_msg(obs, 0, utime);
    return m;
}

Endpoint goal_of_request(const armsil::plan_request_t& m) {
    const Vec3 g(m.goal[0], m.goal[1], m.goal[2]);
    return m.goal_kind == armsil::plan_request_t::GOAL_POSITION ? Endpoint::position(g)
                                                                 : Endpoint::joints(g * kRadPerDeg);
}

namespace {
template <class T>
bool remove_each(std::vector<T>& from, const std::vector<T>& what) {
    bool all = true;
    for (const T& w : what) {
        const auto it = std::find(from.begin(), from.end(), w);
        if (it == from.end()) {
            all = false;
        } else {
            from.erase(it);
        }
    }
    return all;
}
}  // namespace

bool remove_obstacles(ObstacleSet& from, const ObstacleSet& what) {
    const bool s = remove_each(from.spheres, what.spheres), b = remove_each(from.boxes, what.boxes);
    const bool m = remove_each(from.meshes, what.meshes), p = remove_each(from.points, what.points);
    return s && b && m && p;
}

void append_obstacles(ObstacleSet& to, const ObstacleSet& add) {
    to.spheres.insert(to.spheres.end(), add.spheres.begin(), add.spheres.end());
    to.boxes.insert(to.boxes.end(), add.boxes.begin(), add.boxes.end());
    to.meshes.insert(to.meshes.end(), add.meshes.begin(), add.meshes.end());
    to.points.insert(to.points.end(), add.points.begin(), add.points.end());
}

std::string lcm_url_for_port(int port) {
    return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
}

namespace {

// LCM's udpm provider binds INADDR_ANY:port with SO_REUSEADDR, so an
// exclusive bind fails with EADDRINUSE exactly when some LCM bus (or any
// other UDP socket) already listens on the port.
bool udp_port_free(int port) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) return false;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    a.sin_port = htons(static_cast<uint16_t>(port));
    const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    return ok;
}

}  // namespace

int choose_free_lcm_port(uint64_t salt) {
    // splitmix64 spreads consecutive pids over the whole range.
    uint64_t z = salt;
    for (int attempt = 0; attempt < 64; ++attempt) {
        z += 0x9E3779B97F4A7C15ull;
        uint64_t r = z;
        r = (r ^ (r >> 30)) * 0xBF58476D1CE4E5B9ull;
        r = (r ^ (r >> 27)) * 0x94D049BB133111EBull;
        r ^= r >> 31;
        const int port = 20000 + static_cast<int>(r % 40000);
        if (udp_port_free(port)) return port;
    }
    throw std::runtime_error("no free UDP port for a private LCM bus after 64 tries");
}

}  // namespace armsim::sil
