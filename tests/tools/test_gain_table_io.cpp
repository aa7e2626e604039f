/* Gain schedules through the firmware's C table format and back
 * (tools/tune/gain_table_io.cpp): the generated source is compiled with
 * the firmware's own strict flags, loaded, and read with the firmware's
 * gain_schedule_lookup(); the JSON copy parses back to the same schedule;
 * the firmware's tuned table (generated from the committed JSON) matches
 * that JSON. */
// Library headers before CMocka: its fail() macro clashes with std::ios::fail().
#include <fstream>
#include <nlohmann/json.hpp>

#include "armsil_test.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "armtune/gain_table_io.hpp"
#include "armtune/gain_tuner.hpp"

#include "armfw/gain_table_tuned.h"

namespace {

/* A schedule on the tuner's default grid (cell centres, 11 x 16) with
 * seeded random gains covering the whole legal range, ends included. */
armsim::GainSchedule random_schedule(std::uint64_t seed) {
    armsim::ArmModel arm;
    armsim::TuneSettings s;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    std::mt19937_64 rng(seed);
    std::vector<armsim::CellResult> res;
    for (int c = 0; c < g.count(); ++c) {
        armsim::CellResult r;
        r.cell = c;
        for (int j = 0; j < 3; ++j) {
            r.gains[j].kp = std::int32_t(rng() % std::uint64_t(PID_KP_MAX + 1));
            r.gains[j].ki = std::int32_t(rng() % std::uint64_t(PID_KI_MAX + 1));
            r.gains[j].kd = std::int32_t(rng() % std::uint64_t(PID_KD_MAX + 1));
        }
        r.fitness = double(rng() % 1000) * 1e-6;
        res.push_back(r);
    }
    res[0].gains[0] = armsim::GainQ16{0, 0, 0};
    res[1].gains[2] = armsim::GainQ16{PID_KP_MAX, PID_KI_MAX, PID_KD_MAX};
    return armsim::schedule_from_results(g, res, {{"test", true}});
}

std::string temp_dir() {
    char tmpl[] = "/tmp/armsil_gain_io_XXXXXX";
    const char* d = mkdtemp(tmpl);
    if (!d) fail_msg("mkdtemp failed");
    return d;
}

/* Compile C source with the firmware's flags into a shared object and load
 * SYMBOL from it. */
const gain_table_t* compile_and_load(const std::string& csrc, const std::string& symbol, void** handle) {
    const std::string dir = temp_dir();
    const std::string c = dir + "/" + symbol + ".c", so = dir + "/" + symbol + ".so";
    std::ofstream(c) << csrc;
    const char* cc = std::getenv("CC");
    const std::string cmd = std::string(cc && *cc ? cc : "cc") +
                            " -std=c11 -O2 -Wall -Wextra -Werror -Wpedantic -Wshadow -Wstrict-prototypes"
                            " -Wmissing-prototypes -Wdouble-promotion -Wvla -fno-common -mgeneral-regs-only"
                            " -Ifirmware/include -fPIC -shared " + c + " -o " + so;
    if (std::system(cmd.c_str()) != 0) fail_msg("the generated table does not compile with the firmware flags: %s", cmd.c_str());
    *handle = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!*handle) fail_msg("dlopen %s: %s", so.c_str(), dlerror());
    const void* sym = dlsym(*handle, symbol.c_str());
    if (!sym) fail_msg("symbol %s not found in the generated table", symbol.c_str());
    return static_cast<const gain_table_t*>(sym);
}

void expect_lookup_equals_schedule(const gain_table_t* t, const armsim::GainSchedule& s) {
    assert_int_equal(gain_table_validate(t), ARMFW_OK);
    assert_int_equal(t->n_sigma, s.n_sigma);
    assert_int_equal(t->n_eta, s.n_eta);
    assert_int_equal(t->sigma0, s.sigma0);
    assert_int_equal(t->sigma_step, s.sigma_step);
    assert_int_equal(t->eta0, s.eta0);
    assert_int_equal(t->eta_step, s.eta_step);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, t), ARMFW_OK);
    for (int i = 0; i < s.n_sigma; ++i)
        for (int e = 0; e < s.n_eta; ++e) {
            // The firmware's breakpoint i is origin + i * step exactly.
            pid_gains_t out[3];
            gain_schedule_lookup(&gs, s.sigma0 + i * s.sigma_step, s.eta0 + e * s.eta_step, out);
            for (int j = 0; j < 3; ++j) {
                const armsim::GainQ16& want = s.at(i, e).gains[j];
                if (out[j].kp != want.kp || out[j].ki != want.ki || out[j].kd != want.kd)
                    fail_msg("breakpoint (%d, %d) joint %d: firmware reads %d/%d/%d, tuner wrote %d/%d/%d", i, e, j,
                             out[j].kp, out[j].ki, out[j].kd, want.kp, want.ki, want.kd);
            }
        }
}

void test_generated_c_table_reads_back_exactly_through_the_firmware_lookup(void** st) {
    (void)st;
    const armsim::GainSchedule s = random_schedule(11);
    void* h = nullptr;
    const gain_table_t* t = compile_and_load(armsim::gain_schedule_to_c(s, "gain_table_rt", "round trip test"),
                                             "gain_table_rt", &h);
    expect_lookup_equals_schedule(t, s);
    // Between breakpoints the firmware interpolates: at the centre of a
    // cell the result lies within the four corner values.
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, t), ARMFW_OK);
    pid_gains_t mid[3];
    gain_schedule_lookup(&gs, s.sigma0 + s.sigma_step / 2, s.eta0 + s.eta_step / 2, mid);
    const std::int32_t c[4] = {s.at(0, 0).gains[1].kp, s.at(0, 1).gains[1].kp, s.at(1, 0).gains[1].kp,
                               s.at(1, 1).gains[1].kp};
    assert_true(mid[1].kp >= *std::min_element(c, c + 4) && mid[1].kp <= *std::max_element(c, c + 4));
    dlclose(h);
}

void test_generated_table_header_records_command_and_is_byte_deterministic(void** st) {
    (void)st;
    const armsim::GainSchedule s = random_schedule(5);
    const std::string a = armsim::gain_schedule_to_c(s, "gain_table_x", "Command: arm_tune --seed 5\nline */ two");
    const std::string b = armsim::gain_schedule_to_c(s, "gain_table_x", "Command: arm_tune --seed 5\nline */ two");
    assert_true(a == b);
    assert_true(a.find("Command: arm_tune --seed 5") != std::string::npos);
    // A "*/" in the header text must not end the comment (the file still compiles).
    void* h = nullptr;
    const gain_table_t* t = compile_and_load(a, "gain_table_x", &h);
    expect_lookup_equals_schedule(t, s);
    dlclose(h);
}

void test_json_copy_parses_back_to_the_same_schedule(void** st) {
    (void)st;
    const armsim::GainSchedule s = random_schedule(3);
    const armsim::GainSchedule r = armsim::gain_schedule_from_json(armsim::gain_schedule_to_json(s), "mem.json");
    assert_int_equal(r.n_sigma, s.n_sigma);
    assert_int_equal(r.n_eta, s.n_eta);
    assert_int_equal(r.sigma0, s.sigma0);
    assert_int_equal(r.eta_step, s.eta_step);
    for (std::size_t k = 0; k < s.points.size(); ++k) {
        for (int j = 0; j < 3; ++j) assert_true(r.points[k].gains[j] == s.points[k].gains[j]);
        assert_true(r.points[k].fitness == s.points[k].fitness);
    }
    // An in-memory table built from the JSON is what the firmware reads.
    const armsim::FwGainTable fw(r);
    expect_lookup_equals_schedule(fw.table(), s);
}

bool error_mentions(const nlohmann::json& j, const char* needle) {
    try {
        armsim::gain_schedule_from_json(j, "sched.json");
    } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        if (m.find("sched.json") == std::string::npos || m.find(needle) == std::string::npos)
            fail_msg("error \"%s\" does not name the file and %s", m.c_str(), needle);
        return true;
    }
    return false;
}

void test_bad_json_schedule_is_refused_naming_file_and_field(void** st) {
    (void)st;
    const nlohmann::json good = armsim::gain_schedule_to_json(random_schedule(1));
    nlohmann::json j = good;
    j["points"][3]["gains"][1]["kp_q16"] = -5;
    assert_true(error_mentions(j, "points[3].gains[1].kp_q16"));
    j = good;
    j["n_eta"] = 1;
    assert_true(error_mentions(j, "n_eta"));
    j = good;
    j["points"].erase(j["points"].begin());
    assert_true(error_mentions(j, "points"));
    j = good;
    j["format"] = "something-else";
    assert_true(error_mentions(j, "format"));
    j = good;
    j["points"][7]["gains"][0]["kd_q16"] = PID_KD_MAX + 1;
    assert_true(error_mentions(j, "points[7].gains[0].kd_q16"));
}

void test_uniform_table_returns_its_gains_at_every_pose(void** st) {
    (void)st;
    const armsim::GainSetQ16 g{{{100, 200, 300}, {PID_KP_MAX, 0, 7}, {1, 2, PID_KD_MAX}}};
    const armsim::FwGainTable t = armsim::FwGainTable::uniform(g);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, t.table()), ARMFW_OK);
    for (int deg = -200; deg <= 200; deg += 7) {
        pid_gains_t out[3];
        gain_schedule_lookup(&gs, armsim::to_q16(deg * armsim::kRadPerDeg),
                             armsim::to_q16(-deg * 0.7 * armsim::kRadPerDeg), out);
        for (int j = 0; j < 3; ++j)
            assert_true(out[j].kp == g[j].kp && out[j].ki == g[j].ki && out[j].kd == g[j].kd);
    }
}

/* The committed tuned table (linked into libarmfw) is exactly its committed
 * JSON copy, which the plots and docs are drawn from. */
void test_committed_tuned_table_matches_its_json_copy(void** st) {
    (void)st;
    const armsim::GainSchedule s = armsim::load_gain_schedule("docs/data/gain_table_tuned.json");
    expect_lookup_equals_schedule(&gain_table_tuned, s);
    for (const auto& p : s.points) assert_true(p.fitness >= 0.0);
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_generated_c_table_reads_back_exactly_through_the_firmware_lookup),
        cmocka_unit_test(test_generated_table_header_records_command_and_is_byte_deterministic),
        cmocka_unit_test(test_json_copy_parses_back_to_the_same_schedule),
        cmocka_unit_test(test_bad_json_schedule_is_refused_naming_file_and_field),
        cmocka_unit_test(test_uniform_table_returns_its_gains_at_every_pose),
        cmocka_unit_test(test_committed_tuned_table_matches_its_json_copy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
