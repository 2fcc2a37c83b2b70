#!/usr/bin/env bash
# Every `build/app/ratchet …` command in the README's code blocks, run in the order the README gives
# them, so that none of them rots (issue 6, §4):
#   readme_commands.sh RATCHET WORKDIR SOURCE_DIR
#
# The commands run as written, from WORKDIR (so out/… is WORKDIR/out/…), with these substitutions,
# which keep the test to a minute:
#   - assets/… is the source directory's, and the paper's 400-grain scene becomes its 64-grain
#     version (assets/scenes/paper_small.toml);
#   - the benchmarks whose default scene is the paper's get --scene paper_small.toml;
#   - `ratchet serve` runs on a free port (--port 0) until GET /state shows the inspector's state, then gets
#     Ctrl-C (SIGINT) and must exit 0.
# A command fails the test when it exits non-zero. The README's set-up commands are CI's own
# (.ci/run runs the second); the main job of the first must be one of the README's commands.
set -u
ratchet=$1 work=$2 src=$3
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$src" || fail "no source directory $src"

# The commands: lines of ```sh and ```text blocks that start (after an optional "$ ") with
# build/app/ratchet, without their trailing comment.
mapfile -t commands < <(awk '
  /^ *```/ { inblock = !inblock; next }
  inblock {
    line = $0; sub(/^ *(\$ )?/, "", line)
    if (line ~ /^build\/app\/ratchet /) { sub(/ +#.*$/, "", line); print line }
  }' README.md)
((${#commands[@]} >= 10)) || fail "only ${#commands[@]} ratchet commands found in README.md"

# The set-up script's main job is the tour's first command (with --threads 2).
job=$(sed -n 's/^ *job=(\(.*\))$/\1/p' scripts/setup.sh)
[ -n "$job" ] || fail "no main job in scripts/setup.sh"
printf '%s\n' "${commands[@]}" | grep -qxF "build/app/ratchet $job" ||
  printf '%s\n' "${commands[@]}" | grep -qxF "build/app/ratchet ${job% --threads 2}" ||
  fail "the main job of scripts/setup.sh (ratchet $job) is not a README command"
cd "$work" || fail "no work directory $work"

small=assets/scenes/paper_small.toml
n=0
for cmd in "${commands[@]}"; do
  n=$((n + 1))
  c=${cmd#build/app/ratchet }
  c=${c//assets\/scenes\/paper.toml/$small}
  c=$(sed -E "s#(^| )assets/#\\1$src/assets/#g" <<<"$c")
  read -r -a args <<<"$c"
  case ${args[0]} in
    bench)
      case ${args[1]} in step | render) [[ " $c " == *" --scene "* ]] || args+=(--scene "$src/$small") ;; esac ;;
  esac
  echo "[$n] ratchet ${args[*]}"
  if [ "${args[0]}" = serve ]; then
    log=$work/serve-$n.txt
    "$ratchet" "${args[@]}" --port 0 >"$log" 2>&1 &
    pid=$!
    port=
    for _ in $(seq 1 200); do
      port=$(sed -n 's#^ratchet serve: http://[^:]*:\([0-9]*\)/.*#\1#p' "$log")
      [ -n "$port" ] && break
      kill -0 $pid 2>/dev/null || fail "[$n] serve exited early: $(cat "$log")"
      sleep 0.1
    done
    [ -n "$port" ] || { kill -9 $pid; fail "[$n] serve printed no address: $(cat "$log")"; }
    # The first /state can come before the inspector's first frame ({}): ask until it has one.
    answer=
    for _ in $(seq 1 100); do
      exec 3<>"/dev/tcp/127.0.0.1/$port" || fail "[$n] cannot connect to port $port"
      printf 'GET /state HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n' >&3
      answer=$(timeout 10 cat <&3)
      exec 3<&-
      grep -q '"playing"' <<<"$answer" && break
      sleep 0.2
    done
    grep -q '^HTTP/1.1 200' <<<"$answer" || { kill -9 $pid; fail "[$n] GET /state: ${answer%%$'\r'*}"; }
    grep -q '"playing"' <<<"$answer" || { kill -9 $pid; fail "[$n] GET /state has no state after 20 s"; }
    kill -INT $pid
    code=0
    timeout 20 tail --pid=$pid -f /dev/null || { kill -9 $pid; fail "[$n] serve did not stop on SIGINT"; }
    wait $pid || code=$?
    [ $code -eq 0 ] || fail "[$n] serve exited $code on SIGINT: $(tail -3 "$log")"
    continue
  fi
  out=$work/cmd-$n.txt
  timeout 600 "$ratchet" "${args[@]}" >"$out" 2>&1 || fail "[$n] ratchet ${args[*]} exited $?: $(tail -3 "$out")"
done
echo "${#commands[@]} README commands ran"
