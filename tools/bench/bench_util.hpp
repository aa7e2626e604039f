// Small pieces the host benchmarks share (tools/bench/*.cpp).
#pragma once

#include <dirent.h>
#include <time.h>

#include <algorithm>
#include <string>
#include <vector>

namespace bench {

/** CPU time of the calling thread (s): the machine is shared, so the
 *  benchmarks' headline figures use it rather than the wall clock. */
inline double thread_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/** The .json files of host_sim/scenarios (run from the repository root), sorted. */
inline std::vector<std::string> shipped_scenarios() {
    std::vector<std::string> v;
    if (DIR* d = opendir("host_sim/scenarios")) {
        while (dirent* e = readdir(d)) {
            const std::string n = e->d_name;
            if (n.size() > 5 && n.substr(n.size() - 5) == ".json") v.push_back("host_sim/scenarios/" + n);
        }
        closedir(d);
    }
    std::sort(v.begin(), v.end());
    return v;
}

}  // namespace bench
