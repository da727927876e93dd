#!/usr/bin/env bash
# install.sh VENV: build the interface packages beside this script (tf2_msgs: TFMessage, which has
# no PyPI wheel) with colcon and install them into VENV's prefix the way the ros-jazzy wheels lay
# out their files (VENV/lib, VENV/share, site-packages), so rclpy in VENV finds them with no
# sourcing. Needs what ../shared/ros2-cli/install.sh puts into VENV first (colcon, the ament/rosidl
# wheels with their CMake paths fixed). Skips the build when the same sources are installed.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
die() { echo "interfaces/install.sh: $*" >&2; exit 1; }
[ $# -eq 1 ] || { echo "usage: bash interfaces/install.sh VENV" >&2; exit 2; }
PY=$(cd "$1/bin" && pwd)/python3
VENV=$("$PY" -c 'import sys; print(sys.prefix)')
[ -x "$VENV/bin/colcon" ] || die "no colcon in $VENV: run ../shared/ros2-cli/install.sh $VENV first"
PKGS=$(cd "$HERE" && echo $(ls -d */ | tr -d /))
WANT=$( (cd "$HERE" && find . -type f ! -name '*.pyc' | sort | xargs cat; echo "$PY") | sha256sum | cut -d' ' -f1)
STAMP=$VENV/opt/formation_control_interfaces/stamp
if [ "$(cat "$STAMP" 2>/dev/null)" = "$WANT" ] && "$PY" -c 'import tf2_msgs.msg' 2>/dev/null; then
  echo "interfaces: $PKGS already installed in $VENV"; exit 0
fi
TMP=$(mktemp -d "${TMPDIR:-/tmp}/fc-interfaces.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
cp -r "$HERE"/*/ "$TMP/"
mkdir -p "$TMP/ws" && mv "$TMP"/*/ "$TMP/ws/" 2>/dev/null || true
LDP=$VENV/lib
SITE=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
for d in "$SITE"/ros_*.libs; do [ -d "$d" ] && LDP=$LDP:$d; done
cd "$TMP"
if ! env -u PYTHONPATH -u COLCON_PREFIX_PATH PATH="$VENV/bin:$PATH" AMENT_PREFIX_PATH="$VENV" \
  CMAKE_PREFIX_PATH="$VENV" LD_LIBRARY_PATH="$LDP" ROS_DISTRO=jazzy COLCON_HOME="$TMP/colcon-home" \
  colcon --log-base "$TMP/log" build --merge-install --base-paths ws --build-base build \
  --install-base install --cmake-args -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release \
  -DPython3_EXECUTABLE="$PY" >"$TMP/build.log" 2>&1; then
  tail -n 30 "$TMP/build.log" >&2; die "colcon build failed"
fi
mkdir -p "$(dirname "$STAMP")"
(cd install && find lib include share -path share/colcon-core -prune -o ! -type d -print >"$TMP/files" &&
  tar -cf - -T "$TMP/files" | tar -xf - -C "$VENV")
cp "$TMP/files" "$(dirname "$STAMP")/files"
"$PY" -c 'import tf2_msgs.msg' || die "tf2_msgs does not import in $VENV after the install"
echo "$WANT" >"$STAMP"
echo "interfaces: $PKGS installed in $VENV"
