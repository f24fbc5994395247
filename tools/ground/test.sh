#!/usr/bin/env bash
# The ground display's tests: installs what is missing (Debian's chromium, nodejs and npm; npm ci in
# tools/ground, which never downloads a browser), then runs the bridge's tests (node's test
# runner, against the fake controller) and the real-browser test (chromium headless, a real-time
# freefloat-fw run of the paper scenario from BUILD_DIR). Prints how long the install and each test
# took. Screenshots and logs go to BUILD_DIR/ground/.
#
#   tools/ground/test.sh BUILD_DIR [--update-figure]
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
[ $# -ge 1 ] || { echo "usage: tools/ground/test.sh BUILD_DIR [--update-figure]" >&2; exit 2; }
build=$1
shift
[ -x "$build/tools/freefloat/freefloat-fw" ] || {
  echo "tools/ground/test.sh: error: $build/tools/freefloat/freefloat-fw is not built" >&2
  exit 2
}

now() { date +%s%N; }
secs() { local ms=$(( ($(now) - $1) / 1000000 )); printf '%d.%01d s' $((ms / 1000)) $(( (ms % 1000) / 100 )); }

t=$(now)
missing=()
for p in chromium nodejs npm; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# A node that did not come from Debian (nvm, a tarball) is as good: only Debian's is installed here.
if command -v node >/dev/null && command -v npm >/dev/null; then
  kept=()
  for p in "${missing[@]}"; do [ "$p" = nodejs ] || [ "$p" = npm ] || kept+=("$p"); done
  missing=("${kept[@]}")
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "tools/ground/test.sh: installing ${missing[*]} (Debian)"
  sudo=""; [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ ! -f "$here/node_modules/openmct/dist/openmct.js" ] || [ ! -d "$here/node_modules/puppeteer-core" ] ||
   [ "$here/package-lock.json" -nt "$here/node_modules/.package-lock.json" ]; then
  echo "tools/ground/test.sh: npm ci in tools/ground"
  (cd "$here" && PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi
echo "tools/ground/test.sh: install: $(secs "$t")"

status=0
t=$(now)
node --test "$root/tests/ground/bridge_test.mjs" || status=1
echo "tools/ground/test.sh: bridge tests: $(secs "$t")"
t=$(now)
node "$root/tests/ground/ground_display_test.mjs" "$build" "$@" || status=1
echo "tools/ground/test.sh: browser test: $(secs "$t")"
exit $status
