#!/usr/bin/env bash
# Set up fcbt on a fresh Debian machine, then run the default job.
#
#   bash setup.sh              # system packages, .venv, fcbt + what it needs to run, then the default job
#   bash setup.sh --no-run     # the same without the default job
#   bash setup.sh --dev        # also the test and browser tools (pytest, hypothesis, ruff, playwright, chromium)
#
# Why it is done this way: pip cannot resolve robosuite 1.5.2 and lerobot 0.6.1 together (robosuite pins
# mink==0.0.5, which needs numpy<2, while lerobot needs numpy>=2; robosuite also declares opencv-python,
# which clashes with opencv-python-headless, and pynput, which needs a compiler). So instead of letting pip
# resolve, the exact set in requirements.lock, known to work together, is installed with --no-deps, and fcbt
# itself is installed editable on top, also with --no-deps. The result is the same on every machine.
set -euo pipefail
cd "$(dirname "$0")"

run_default_job=1
dev=0
for argument in "$@"; do
    case "$argument" in
        --no-run) run_default_job=0 ;;
        --dev) dev=1 ;;
        *) echo "setup.sh: unknown option $argument (only --no-run and --dev)" >&2; exit 2 ;;
    esac
done

# EGL and OSMesa for offscreen MuJoCo rendering, graphviz for tree rendering, ffmpeg for video; with --dev,
# chromium for the mask editor's browser test (Playwright drives Debian's chromium; it downloads none itself).
debian_packages=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libosmesa6 graphviz ffmpeg)
[ "$dev" -eq 0 ] || debian_packages+=(chromium)
missing=()
for package in "${debian_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup.sh: installing Debian packages: ${missing[*]}"
    sudo_cmd=()
    [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
    apt_log=$(mktemp)
    if ! { "${sudo_cmd[@]}" apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
        "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >"$apt_log" 2>&1; then
        cat "$apt_log" >&2
        echo "setup.sh: apt-get failed (log above)" >&2
        exit 1
    fi
    rm -f "$apt_log"
fi

# Python 3.12 (lerobot >= 0.5 needs it): on PATH, or installed by pyenv without being selected.
find_python() {
    if command -v python3.12 >/dev/null 2>&1 && python3.12 -c '' 2>/dev/null; then
        command -v python3.12
        return
    fi
    if command -v pyenv >/dev/null 2>&1; then
        local candidate
        for candidate in "$(pyenv root)"/versions/3.12*/bin/python3; do
            [ -x "$candidate" ] && { echo "$candidate"; return; }
        done
    fi
    return 1
}
python=$(find_python) || {
    echo "setup.sh: Python 3.12 not found (looked for python3.12 on PATH and in pyenv's versions)." >&2
    echo "          Install it (e.g. 'pyenv install 3.12') and run setup.sh again." >&2
    exit 1
}

if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null; then
    echo "setup.sh: creating .venv with $python"
    rm -rf .venv
    "$python" -m venv .venv
fi
# pip quietly, without the notes some machines' pip configuration adds for local indexes that are absent.
pip_install() {
    .venv/bin/python -m pip install -q --disable-pip-version-check "$@" 2>&1 \
        | { grep -v "is ignored: it is neither a file nor a directory" || true; }
    return "${PIPESTATUS[0]}"
}
pip_install pip==26.3
pip_install --no-deps -r requirements.lock
[ "$dev" -eq 0 ] || pip_install --no-deps -r requirements-dev.lock
pip_install --no-deps --no-build-isolation -e .
.venv/bin/python -c 'import fcbt, robosuite, lerobot, torch, py_trees, mujoco, cv2' 2>/dev/null \
    || { echo "setup.sh: the installed environment does not import; see the errors above" >&2; exit 1; }
echo "setup.sh: $(.venv/bin/fcbt --version) installed in .venv"

if [ "$run_default_job" -eq 1 ]; then
    echo "setup.sh: running the default job (the shipped tree tasks/grasp.yaml in robosuite), results in out/grasp/"
    MUJOCO_GL="${MUJOCO_GL:-egl}" .venv/bin/fcbt run tasks/grasp.yaml --sim --seed 0 --no-live --out out/grasp
fi
