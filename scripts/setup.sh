#!/usr/bin/env bash
# Ratchet's one set-up script, behind the README's two commands:
#   scripts/setup.sh run    install what is missing, build, run the main job on the default scene
#   scripts/setup.sh test   install what is missing, build, run the whole test suite (ctest)
# Idempotent: packages already installed are not touched, the build is incremental, so a second
# call with nothing changed takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

mode=${1:-}
case $mode in run | test) ;; *) echo "usage: scripts/setup.sh run|test" >&2; exit 2 ;; esac

# Debian 12 packages. The build needs the first group; the renderer, scene loader and server of the
# next milestones use the rest, installed now so a fresh machine is set up once.
packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev catch2 libcli11-dev libbox2d-dev
  clang libclang-rt-14-dev
  libosmesa6-dev libimgui-dev libstb-dev zlib1g-dev fonts-dejavu-core libtomlplusplus-dev libcpp-httplib-dev
  libjpeg62-turbo-dev
)
# The browser test of `ratchet serve` (tests/browser) drives Debian's Chromium with playwright-core
# from npm, and the test of `ratchet render --mp4` needs ffmpeg; only the test command needs them
# (Node.js from Debian unless one is already installed).
if [ "$mode" = test ]; then
  packages+=(chromium ffmpeg clang-format)  # ffmpeg: the render --mp4 test; clang-format: the format test
  command -v npm > /dev/null || packages+=(nodejs npm)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo > /dev/null || {
      echo "setup: ${missing[*]} must be installed, which needs root or sudo (neither is available)" >&2
      exit 1
    }
    sudo=(sudo)
  fi
  "${sudo[@]}" apt-get update -qq
  # Set under sudo, which drops the caller's environment.
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build=${RATCHET_BUILD_DIR:-build}
# Configured when there is no build.ninja: a configure that failed or was interrupted leaves a
# CMakeCache.txt without one.
if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --parallel "$(nproc)"

if [ "$mode" = run ]; then
  # The main job: the paper's experiment on its 400-grain sample, shortened to 4 load cycles
  # (about 4 minutes on an idle 2-core machine). A completed main job is left as it is and an interrupted one resumed;
  # if it cannot be resumed (another scene text, another --cycles, a damaged checkpoint: exit 2), the
  # reason is printed and it runs afresh (ratchet run keeps the old one in out/paper/backup-N); a
  # resumed run that fails (exit 1) is not run again.
  job=(run assets/scenes/paper.toml -o out/paper --cycles 4 --threads 2)
  if [ -e out/paper/run.json ]; then
    why=$(mktemp)
    rc=0
    "$build/app/ratchet" "${job[@]}" --resume 2>"$why" || rc=$?
    if [ "$rc" -ne 2 ]; then
      cat "$why" >&2
      rm -f "$why"
      exit "$rc"
    fi
    echo "scripts/setup.sh: out/paper cannot be resumed ($(sed 's/^ratchet: //' "$why" | head -1)); running it afresh" >&2
    rm -f "$why"
  fi
  "$build/app/ratchet" "${job[@]}"
else
  # playwright-core for the browser test, at the version package-lock.json pins (1.61, the last
  # that runs on Debian 12's Node.js 18); skipped when present. The marker is written after a
  # complete `npm ci`, so that an interrupted one is done again.
  node_major=$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)
  if [ "$node_major" -lt 18 ]; then
    echo "setup: the browser test needs Node.js 18 or later; $(command -v node || echo 'no node') is $(node --version 2>/dev/null || echo 'missing')" >&2
    exit 1
  fi
  (
    cd tests/browser
    want=$(sed -n 's/.*"playwright-core": "\([0-9.]*\)".*/\1/p' package.json)
    have=$(cat node_modules/.ratchet-installed 2>/dev/null || true)
    if [ "$want" != "$have" ]; then
      npm ci --no-audit --no-fund --loglevel=error
      echo "$want" > node_modules/.ratchet-installed
    fi
  )
  ctest --test-dir "$build" --output-on-failure --parallel "$(nproc)"
fi
