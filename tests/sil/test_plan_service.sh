#!/usr/bin/env bash
# The planner as a service (arm_planner --serve, docs/planner.md): on its own
# LCM port, the Python example client (docs/examples/plan_client.py) asks
#  1. for a plan around a sphere: solved, and the path (start + the plan_t's
#     waypoints) is collision-free by the independent checker (arm_checkpath),
#     while the straight path it replaces is not;
#  2. for a goal inside the sphere: a clear refusal (goal_in_collision, the
#     message saying the pose itself is blocked and by which obstacle), no plan;
#  3. with a request signed by another key: no answer, counted as refused;
# and the key file is refused when others may read it, and without --serve.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
planner=$B/bin/arm_planner
check=$B/bin/arm_checkpath
client=docs/examples/plan_client.py
scenario=tests/sil/data/service_sphere.json
out=$(mktemp -d /tmp/armsil_service_test.XXXXXX)
pid=
cleanup() { [[ -n "$pid" ]] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$out"; }
trap cleanup EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
for x in "$planner" "$check"; do [[ -x "$x" ]] || { echo "FAIL: $x missing (make all)"; exit 1; }; done
tools/lcm-route.sh || { echo "FAIL: no loopback multicast route"; exit 1; }

key=$out/service.key
"$planner" --make-key "$key" || fail "--make-key failed"
[[ $(stat -c %a "$key") == 600 ]] || fail "key file mode $(stat -c %a "$key"), expected 600"
"$planner" --make-key "$key" 2>/dev/null && fail "--make-key overwrote an existing key"

# A port no other LCM bus on this machine uses (an exclusive bind succeeds).
port=$(python3 -c '
import os, random, socket
r = random.Random(os.getpid())
for _ in range(64):
    p = r.randrange(20000, 60000)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("", p)); print(p); break
    except OSError: pass
    finally: s.close()
')
url="udpm://239.255.76.67:$port?ttl=0"

# The key file's checks, and the in-run key is never replaced by one.
cp "$key" "$out/open.key" && chmod 644 "$out/open.key"
msg=$("$planner" "$scenario" --serve --key-file "$out/open.key" --lcm-url "$url" 2>&1)
[[ $? -eq 2 && "$msg" == *"mode 0644 lets other users read"* ]] || fail "a mode-0644 key file was not refused: $msg"
msg=$("$planner" "$scenario" --key-file "$key" --lcm-url "$url" 2>&1)
[[ $? -eq 2 && "$msg" == *"--key-file only goes with --serve"* ]] || fail "--key-file without --serve: $msg"
msg=$(python3 "$client" --lcm-url "$url" --key-file "$out/open.key" --scenario "$scenario" 2>&1)
[[ $? -eq 2 && "$msg" == *"mode 0644"* ]] || fail "the client took a mode-0644 key file: $msg"

"$planner" "$scenario" --serve --key-file "$key" --lcm-url "$url" 2>"$out/planner.log" &
pid=$!
for _ in $(seq 100); do grep -q "serving plan_request_t" "$out/planner.log" && break; sleep 0.1; done
grep -q "serving plan_request_t" "$out/planner.log" || fail "the service did not start: $(cat "$out/planner.log")"

# ---- 1. a plan around the sphere ---------------------------------------------
python3 "$client" --lcm-url "$url" --key-file "$key" --scenario "$scenario" --out "$out/plan.json" \
  >"$out/client1.log" 2>&1
rc=$?
[[ $rc -eq 0 ]] || fail "solvable request: client exit $rc: $(cat "$out/client1.log")"
python3 - "$out/plan.json" <<'PY' || fail "solvable request: the reply"
import json, sys
r = json.load(open(sys.argv[1]))
print(f"solved: status {r['status_name']}, plan {r['plan_id']}, {len(r['waypoints_deg'])} waypoints, "
      f"{r['path_length_rad']:.3f} rad, map {r['map_time_ms']:.1f} ms + plan {r['plan_time_ms']:.1f} ms")
ok = r["status_name"] == "solved" and r["plan_id"] > 0 and len(r["waypoints_deg"]) >= 2
ok &= abs(r["waypoints_deg"][-1][0] - 60) < 1e-3 and abs(r["waypoints_deg"][-1][1] - 20) < 1e-3
sys.exit(0 if ok else 1)
PY
"$check" "$scenario" "$out/plan.json" || fail "the served path is not collision-free (arm_checkpath exit $?)"
echo '{"waypoints_deg": [[60, 20, 40]]}' >"$out/straight.json"
"$check" "$scenario" "$out/straight.json" >/dev/null
[[ $? -eq 1 ]] || fail "the straight path should collide (the check would prove nothing)"

# ---- 2. a blocked goal: a clear refusal --------------------------------------
python3 "$client" --lcm-url "$url" --key-file "$key" --scenario "$scenario" --goal-deg 0 20 40 \
  --out "$out/blocked.json" >"$out/client2.log" 2>&1
rc=$?
[[ $rc -eq 3 ]] || fail "blocked goal: client exit $rc (expected 3, refused): $(cat "$out/client2.log")"
python3 - "$out/blocked.json" <<'PY' || fail "blocked goal: the refusal"
import json, sys
r = json.load(open(sys.argv[1]))
print(f"refused: {r['status_name']}: {r['message']}")
m = r["message"]
ok = r["status_name"] == "goal_in_collision" and r["plan_id"] == 0 and not r["waypoints_deg"]
ok &= "goal_in_collision" in m and "pose itself" in m and "sphere 0" in m
sys.exit(0 if ok else 1)
PY

# ---- 3. another key: no answer, counted ----------------------------------------
"$planner" --make-key "$out/other.key"
python3 "$client" --lcm-url "$url" --key-file "$out/other.key" --scenario "$scenario" --timeout 2 \
  >"$out/client3.log" 2>&1
rc=$?
[[ $rc -eq 1 ]] || fail "a request under another key was answered (client exit $rc)"

kill -INT "$pid"; wait "$pid"; pid=
tail -1 "$out/planner.log"
grep -q "rejected_auth [1-9]" "$out/planner.log" || fail "the forged requests were not counted: $(tail -1 "$out/planner.log")"
[[ $fails -eq 0 ]] && echo "plan service: all checks passed" || echo "plan service: $fails check(s) failed"
exit $((fails > 0))
