#include "armsim/json_check.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace armsim {
namespace jsonck {

nlohmann::json parse_file(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) throw std::runtime_error(path + ": not a regular file (a directory?)");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw std::runtime_error(path + ": cannot read: " + std::strerror(errno));
    const std::string text = ss.str();
    struct TooDeep {};
    try {
        // Refused while parsing, before anything deep is built (or printed).
        return nlohmann::json::parse(text, [](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
            if (depth > kMaxJsonDepth) throw TooDeep{};
            return true;
        });
    } catch (const TooDeep&) {
        throw std::runtime_error(path + ": nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
}

std::string join(const std::string& where, const std::string& field) {
    if (!where.empty() && where.back() == ':') return where + " " + field;
    return where + "." + field;
}

namespace {
// Keep messages short when someone passes a huge array by mistake.
std::string brief(const nlohmann::json& got) {
    std::string s = got.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

const nlohmann::json& member(const nlohmann::json& j, const std::string& where,
                             const char* field, const std::string& what) {
    auto it = j.find(field);
    if (it == j.end())
        throw std::runtime_error(join(where, field) + ": expected " + what + ", missing");
    return *it;
}

double checked_number(const nlohmann::json& v, const std::string& where, const std::string& field,
                      double lo, double hi, bool open_lo, const std::string& what) {
    if (!v.is_number()) fail(where, field, what, v);
    const double x = v.get<double>();
    const bool ok = std::isfinite(x) && (open_lo ? x > lo : x >= lo) && x <= hi;
    if (!ok) fail(where, field, what, v);
    return x;
}
}  // namespace

void fail(const std::string& where, const std::string& field, const std::string& what,
          const nlohmann::json& got) {
    throw std::runtime_error(join(where, field) + ": expected " + what + ", got " + brief(got));
}

void fail(const std::string& where, const std::string& message) {
    throw std::runtime_error(where + ": " + message);
}

void require_object(const nlohmann::json& j, const std::string& where) {
    if (!j.is_object())
        throw std::runtime_error(where + ": expected a JSON object, got " + brief(j));
}

void reject_unknown_keys(const nlohmann::json& j, const std::string& where,
                         std::initializer_list<const char*> known) {
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool ok = false;
        for (const char* k : known) ok = ok || it.key() == k;
        if (!ok) {
            std::string list;
            for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
            throw std::runtime_error(join(where, it.key()) + ": unknown field (expected one of " +
                                     list + ")");
        }
    }
}

bool has(const nlohmann::json& j, const char* field) { return j.find(field) != j.end(); }

double number(const nlohmann::json& j, const std::string& where, const char* field, double lo,
              double hi, const std::string& what) {
    return checked_number(member(j, where, field, what), where, field, lo, hi, false, what);
}

double number_above(const nlohmann::json& j, const std::string& where, const char* field,
                    double lo, double hi, const std::string& what) {
    return checked_number(member(j, where, field, what), where, field, lo, hi, true, what);
}

long long integer(const nlohmann::json& j, const std::string& where, const char* field,
                  long long lo, long long hi, const std::string& what) {
    const nlohmann::json& v = member(j, where, field, what);
    if (!v.is_number_integer()) fail(where, field, what, v);
    const long long x = v.get<long long>();
    if (x < lo || x > hi) fail(where, field, what, v);
    return x;
}

bool boolean(const nlohmann::json& j, const std::string& where, const char* field) {
    const nlohmann::json& v = member(j, where, field, "true or false");
    if (!v.is_boolean()) fail(where, field, "true or false", v);
    return v.get<bool>();
}

std::string string(const nlohmann::json& j, const std::string& where, const char* field) {
    const nlohmann::json& v = member(j, where, field, "a string");
    if (!v.is_string()) fail(where, field, "a string", v);
    return v.get<std::string>();
}

Vec3 vec3(const nlohmann::json& j, const std::string& where, const char* field, double lo,
          double hi, const std::string& what, double scale) {
    const std::string arr_what = "an array of 3 numbers, each " + what;
    const nlohmann::json& v = member(j, where, field, arr_what);
    if (!v.is_array() || v.size() != 3) fail(where, field, arr_what, v);
    Vec3 out;
    for (int i = 0; i < 3; ++i) {
        const std::string f = std::string(field) + "[" + std::to_string(i) + "]";
        out[i] = scale * checked_number(v[static_cast<size_t>(i)], where, f, lo, hi, false, what);
    }
    return out;
}

}  // namespace jsonck
}  // namespace armsim
