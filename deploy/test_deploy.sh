#!/usr/bin/env bash
# test_deploy.sh BUILD_DIR: checks the install rules and Debian packages of
# cmake/SageInstall.cmake on a configured and built tree (CTest test; about 10-30 s).
#   1. `cmake --install --component C` (DESTDIR staging, prefix /usr) installs each role's
#      files; the templates have no @SAGE_*@ left; a /usr/local install points its units
#      at /usr/local.
#   2. Every unit's EnvironmentFile and ExecStart binary is installed, every ${VAR} /
#      $VAR in ExecStart is defined in the environment file, every path an environment
#      file names under the prefix or /etc/sage is installed, the installed YAML given to
#      --config loads (<binary> --config FILE --print-config, host builds), every DDS
#      profile of deploy/dds is installed and parses.
#   3. `systemd-analyze verify` of the staged units (skipped when systemd-analyze is
#      missing): any message is a failure.
#   4. `cpack -G DEB` makes sage-common, sage-drone and sage-workstation; `dpkg-deb -I`
#      shows the expected Depends, conffiles and maintainer scripts, `dpkg-deb -c` the
#      expected files.
#   5. Every NEEDED library of every packaged binary comes from a package the binary's
#      package (or sage-common) depends on (host-architecture packages only).
# Exit 0 when everything passed, 1 with one "FAIL:" line per problem otherwise.
set -uo pipefail

BUILD="${1:?usage: test_deploy.sh BUILD_DIR}"
BUILD="$(cd "$BUILD" && pwd)" || exit 1
[ -f "$BUILD/cmake_install.cmake" ] || { echo "FAIL: $BUILD is not a configured build"; exit 1; }

T="$(mktemp -d "${TMPDIR:-/tmp}/sage-deploy-test.XXXXXX")"
trap 'rm -rf "$T"' EXIT
FAILS=0
START=$SECONDS
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
ok() { echo "ok:   $*"; }
skip() { echo "SKIP: $*"; }
phase() { echo "--- $* ($((SECONDS - START)) s)"; }

ROLES=(common drone workstation)
ETC=etc/sage
# What each package must contain (paths relative to /).
declare -A FILES=(
  [common]="usr/bin/sage-topic usr/bin/sage-mission usr/share/sage/dds/localhost.xml
    usr/share/sage/dds/shm.xml usr/share/sage/dds/wifi-drone.xml
    usr/share/sage/dds/wifi-workstation.xml usr/share/sage/dds/README.md
    usr/lib/sysctl.d/60-sage-dds.conf usr/share/doc/sage/operations.md"
  [drone]="usr/bin/sage-voxl-bridge usr/bin/sage-explorer
    usr/lib/systemd/system/sage-voxl-bridge.service usr/lib/systemd/system/sage-explorer.service
    $ETC/drone.env $ETC/explorer.yaml $ETC/voxl-bridge.yaml"
  [workstation]="usr/bin/sage-clip-server usr/lib/systemd/system/sage-clip-server.service
    $ETC/workstation.env usr/share/sage/tools/clip/convert_openai.py
    usr/share/sage/tools/clip/sage_clip_model.py"
)
# Depends each package must list (package names; alternatives and versions aside).
declare -A DEPENDS=(
  [common]="libc6 libstdc++6 libddsc0debian libspdlog1.10"
  [drone]="sage-common libc6 libstdc++6 libddsc0debian libyaml-cpp0.7 libspdlog1.10
    libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406"
  [workstation]="sage-common libc6 libstdc++6 libddsc0debian libyaml-cpp0.7 libspdlog1.10
    libtorch1.13 libopenblas0-pthread libopencv-core406 libopencv-imgcodecs406"
)
declare -A CONFFILES=(
  [drone]="/$ETC/drone.env /$ETC/explorer.yaml /$ETC/voxl-bridge.yaml"
  [workstation]="/$ETC/workstation.env"
)
declare -A UNIT_ENV=([drone]=drone.env [workstation]=workstation.env)
# Paths an environment file may name that no package installs (the operator provides them).
EXTERNAL_RE='^(/run/mpa|/var/lib/sage/|/var/lib/sage-explorer)'

# ---------------------------------------------------------------- 1. cmake --install
phase "cmake --install per component (DESTDIR $T/stage/<component>, prefix /usr)"
for c in "${ROLES[@]}"; do
  if ! DESTDIR="$T/stage/$c" cmake --install "$BUILD" --prefix /usr --component "$c" \
      >"$T/install-$c.log" 2>&1; then
    fail "cmake --install --component $c failed:"; sed 's/^/      /' "$T/install-$c.log" | tail -20
  fi
  mkdir -p "$T/stage/$c"
  for f in ${FILES[$c]}; do
    [ -e "$T/stage/$c/$f" ] || fail "component $c does not install /$f"
  done
done
# One host with every role: the view the units and env files are checked against.
mkdir -p "$T/root"
for c in "${ROLES[@]}"; do cp -al "$T/stage/$c/." "$T/root/" 2>/dev/null || cp -a "$T/stage/$c/." "$T/root/"; done
left="$(grep -rl '@SAGE_[A-Z]*@' "$T/root/$ETC" "$T/root/usr/lib/systemd/system" 2>/dev/null)"
[ -z "$left" ] || fail "placeholders left in: ${left//$T\/root/}"
if DESTDIR="$T/local" cmake --install "$BUILD" --prefix /usr/local --component drone \
    >"$T/install-local.log" 2>&1; then
  u="$T/local/usr/local/lib/systemd/system/sage-explorer.service"
  if [ -f "$u" ]; then
    grep -q '^ExecStart=/usr/local/bin/sage-explorer ' "$u" \
      || fail "--prefix /usr/local: sage-explorer.service does not run /usr/local/bin/sage-explorer"
  fi
  grep -q "^SAGE_DDS_CONFIG=file:///usr/local/share/sage/dds/wifi-drone.xml$" "$T/local/$ETC/drone.env" \
    || fail "--prefix /usr/local: drone.env does not point at /usr/local/share/sage/dds/wifi-drone.xml"
else
  fail "cmake --install --prefix /usr/local --component drone failed (log: $(tail -3 "$T/install-local.log"))"
fi
[ "$FAILS" = 0 ] && ok "install rules: ${ROLES[*]}"

# Every DDS profile of the source tree is installed.
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for x in "$SRC"/deploy/dds/*.xml; do
  [ -e "$T/stage/common/usr/share/sage/dds/$(basename "$x")" ] \
    || fail "component common does not install the DDS profile $(basename "$x")"
done

# ---------------------------------------------------------------- 2. references
phase "units and environment files: referenced paths and variables"
for unit in "$T"/root/usr/lib/systemd/system/sage-*.service; do
  [ -f "$unit" ] || continue
  u="$(basename "$unit")"
  envs=()
  while read -r e; do
    e="${e#-}"
    if [ -f "$T/root$e" ]; then envs+=("$T/root$e"); else fail "$u: EnvironmentFile=$e is not installed"; fi
  done < <(sed -n 's/^EnvironmentFile=//p' "$unit")
  [ ${#envs[@]} -gt 0 ] || fail "$u: no EnvironmentFile"
  exec_line="$(sed -n 's/^ExecStart=//p' "$unit")"
  bin="${exec_line%% *}"
  [ -x "$T/root$bin" ] || fail "$u: ExecStart binary $bin is not installed (or not executable)"
  for v in $(grep -o '\${\?[A-Z_][A-Z0-9_]*}\?' <<<"$exec_line" | tr -d '${}' | sort -u); do
    cat "${envs[@]}" 2>/dev/null | grep -q "^$v=" || fail "$u: ExecStart uses \$$v, which ${envs[*]//$T\/root/} does not define"
  done
  # The installed configuration must load: run the staged binary with it and --print-config.
  if [[ "$exec_line" =~ --config\ \$\{([A-Z_][A-Z0-9_]*)\} ]]; then
    v="${BASH_REMATCH[1]}"
    cfg="$(cat "${envs[@]}" 2>/dev/null | sed -n "s/^$v=//p" | tail -1)"
    cfg="${cfg%\"}"; cfg="${cfg#\"}"
    if [ -n "$cfg" ] && [ -f "$T/root$cfg" ] && [ -x "$T/root$bin" ]; then
      if out="$("$T/root$bin" --config "$T/root$cfg" --print-config 2>&1)"; then
        :
      elif [ $? = 126 ]; then
        skip "$u: $bin does not run on this host: $cfg not checked"
      else
        fail "$u: $bin --config $cfg --print-config fails:"; sed "s|$T/root||g; s/^/      /" <<<"$out" | tail -5
      fi
    fi
  fi
  grep -q '^StandardOutput=journal' "$unit" || fail "$u: StandardOutput is not the journal"
  grep -q "^SyslogIdentifier=${u%.service}$" "$unit" || fail "$u: SyslogIdentifier is not ${u%.service}"
  grep -q '^Restart=on-failure' "$unit" || fail "$u: no Restart=on-failure"
done
grep -q '^After=.*sage-voxl-bridge.service' "$T/root/usr/lib/systemd/system/sage-explorer.service" 2>/dev/null \
  || fail "sage-explorer.service is not ordered after sage-voxl-bridge.service"
for c in drone workstation; do
  env="$T/root/$ETC/${UNIT_ENV[$c]}"
  [ -f "$env" ] || continue
  for v in SAGE_DDS_DOMAIN SAGE_DDS_IFACE SAGE_DDS_PEER SAGE_DDS_CONFIG SAGE_LOG_LEVEL; do
    grep -q "^$v=" "$env" || fail "${UNIT_ENV[$c]}: $v is not set"
  done
  while IFS='=' read -r k val; do
    val="${val%\"}"; val="${val#\"}"
    path="${val#file://}"
    case "$path" in /*) ;; *) continue;; esac
    if [[ "$path" =~ $EXTERNAL_RE ]]; then continue; fi
    [ -e "$T/root$path" ] || fail "${UNIT_ENV[$c]}: $k=$val, which no install rule provides"
  done < <(grep -E '^[A-Z_][A-Z0-9_]*=' "$env")
done
if command -v python3 >/dev/null 2>&1; then
  bad="$(python3 - "$T"/root/usr/share/sage/dds/*.xml <<'PY'
import os, sys, xml.etree.ElementTree as E
for f in sys.argv[1:]:
    try:
        E.parse(f)
    except (E.ParseError, OSError) as e:
        print(f"{os.path.basename(f)} ({e})")
PY
)"
  [ -z "$bad" ] || fail "DDS profiles that are not well-formed XML: $bad"
fi
[ "$FAILS" = 0 ] && ok "every EnvironmentFile, ExecStart binary, variable and configuration path is installed"

# ---------------------------------------------------------------- 3. systemd-analyze verify
phase "systemd-analyze verify"
if command -v systemd-analyze >/dev/null 2>&1 && [ -d /usr/lib/systemd/system ]; then
  # --root checks ExecStart inside the staged tree; it needs systemd's own units there too.
  mkdir -p "$T/root/usr/lib/systemd/system"
  cp -an /usr/lib/systemd/system/. "$T/root/usr/lib/systemd/system/" 2>/dev/null
  units=("$T"/root/usr/lib/systemd/system/sage-*.service)
  if [ -f "${units[0]}" ]; then
    out="$(systemd-analyze verify --root="$T/root" "${units[@]}" 2>&1)"; rc=$?
    if [ $rc != 0 ] || [ -n "$out" ]; then
      fail "systemd-analyze verify (exit $rc):"; sed "s|$T/root||g; s/^/      /" <<<"$out"
    else
      ok "systemd-analyze verify: $(cd "$T/root/usr/lib/systemd/system" && ls sage-*.service | tr '\n' ' ')"
    fi
  fi
else
  skip "systemd-analyze not available: units not verified (apt-get install systemd)"
fi

# ---------------------------------------------------------------- 4. cpack -G DEB
phase "cpack -G DEB"
if ! command -v dpkg-deb >/dev/null 2>&1; then
  skip "dpkg-deb not available: packages not built or checked"
elif ! cpack -G DEB --config "$BUILD/CPackConfig.cmake" -B "$T/pkg" >"$T/cpack.log" 2>&1; then
  fail "cpack -G DEB failed:"; sed 's/^/      /' "$T/cpack.log" | tail -20
else
  host_arch="$(dpkg --print-architecture)"
  declare -A DEB=()
  for c in "${ROLES[@]}"; do
    deb="$(ls "$T"/pkg/sage-"$c"_*.deb 2>/dev/null | head -1)"
    if [ -z "$deb" ]; then fail "cpack made no sage-$c package ($(ls "$T/pkg" | tr '\n' ' '))"; continue; fi
    DEB[$c]="$deb"
    name="$(basename "$deb")"; before=$FAILS
    [ "$(dpkg-deb -f "$deb" Package)" = "sage-$c" ] || fail "$name: Package is not sage-$c"
    depends="$(dpkg-deb -f "$deb" Depends)"
    names=" $(tr ',|' '\n\n' <<<"$depends" | sed 's/(.*)//; s/[[:space:]]//g' | grep -v '^$' | tr '\n' ' ') "
    for d in ${DEPENDS[$c]}; do
      [[ "$names" == *" $d "* ]] || fail "$name: Depends lacks $d (has: $depends)"
    done
    if [ "$c" != common ]; then
      v="$(dpkg-deb -f "$deb" Version)"
      grep -q "sage-common (= $v)" <<<"$depends" || fail "$name: does not depend on sage-common (= $v)"
    fi
    listing="$(dpkg-deb -c "$deb" | awk '{print $6}' | sed 's|^\./||')"
    for f in ${FILES[$c]}; do
      grep -qx "$f" <<<"$listing" || fail "$name: does not contain /$f"
    done
    mkdir -p "$T/ctl/$c"
    dpkg-deb -e "$deb" "$T/ctl/$c"
    for f in ${CONFFILES[$c]:-}; do
      grep -qx "$f" "$T/ctl/$c/conffiles" 2>/dev/null || fail "$name: $f is not a conffile"
    done
    for s in postinst prerm postrm; do
      [ -f "$T/ctl/$c/$s" ] || continue
      sh -n "$T/ctl/$c/$s" 2>/dev/null || fail "$name: $s is not valid sh"
      [ -x "$T/ctl/$c/$s" ] || fail "$name: $s is not executable"
    done
    if [ "$c" = common ]; then
      grep -q '60-sage-dds.conf' "$T/ctl/$c/postinst" 2>/dev/null || fail "$name: postinst does not apply the sysctl file"
    else
      grep -q 'daemon-reload' "$T/ctl/$c/postinst" 2>/dev/null || fail "$name: postinst does not run systemctl daemon-reload"
    fi
    [ "$FAILS" = "$before" ] && ok "$name: Depends $depends"
  done

  # -------------------------------------------------------------- 5. NEEDED closure
  phase "NEEDED libraries of the packaged binaries vs Depends"
  if ! command -v objdump >/dev/null 2>&1; then
    skip "objdump not available: library dependencies not checked"
  else
    MULTIARCH="$(gcc -print-multiarch 2>/dev/null || true)"
    : >"$T/needed"; : >"$T/allowed"
    for c in "${!DEB[@]}"; do
      deb="${DEB[$c]}"; name="$(basename "$deb")"
      if [ "$(dpkg-deb -f "$deb" Architecture)" != "$host_arch" ]; then
        skip "$name: not $host_arch, libraries not checked"; continue
      fi
      # What the package may take libraries from: its Depends (and sage-common's, when it
      # depends on sage-common), as "<package> <name>" lines.
      for d in "$deb" $(grep -q 'sage-common' <<<"$(dpkg-deb -f "$deb" Depends)" && echo "${DEB[common]:-}"); do
        dpkg-deb -f "$d" Depends | tr ',|' '\n\n' | sed 's/(.*)//; s/[[:space:]]//g' | grep -v '^$' \
          | sed "s/^/$name /" >>"$T/allowed"
      done
      mkdir -p "$T/x/$c"
      dpkg-deb -x "$deb" "$T/x/$c"
      while IFS= read -r -d '' f; do
        [ "$(head -c 4 "$f" | od -An -c | tr -d ' ')" = '177ELF' ] || continue
        objdump -p "$f" 2>/dev/null \
          | awk -v n="$name" -v f="${f#"$T/x/$c"}" '$1 == "NEEDED" {print n, f, $2}' >>"$T/needed"
      done < <(find "$T/x/$c" -type f -perm -u+x -print0)
    done
    # soname -> library path (ldconfig cache, host multiarch) -> owning package (one dpkg -S).
    ldconfig -p | awk -v ma="/$MULTIARCH/" 'NR > 1 && (ma == "//" || index($NF, ma)) && !($1 in p) {p[$1] = $NF}
      END {for (s in p) print s, p[s]}' >"$T/ldcache"
    awk 'NR == FNR {need[$3] = 1; next} ($1 in need)' "$T/needed" "$T/ldcache" >"$T/paths"
    : >"$T/cands"
    while read -r so p; do
      r="$(readlink -f "$p")"
      printf '%s %s\n%s %s\n%s %s\n%s /usr%s\n' "$so" "$p" "$so" "$r" "$so" "${r#/usr}" "$so" "${r#/usr}" >>"$T/cands"
    done <"$T/paths"
    mapfile -t cands < <(awk '{print $2}' "$T/cands" | sort -u)
    [ ${#cands[@]} -gt 0 ] || cands=(/nonexistent)
    # "pkg1:arch, pkg2:arch: /path" -> "pkg1 /path" and "pkg2 /path"
    dpkg -S "${cands[@]}" 2>/dev/null | awk '
      { i = index($0, ": /"); if (i == 0) next
        n = split(substr($0, 1, i - 1), o, ", ")
        for (k = 1; k <= n; k++) { sub(/:.*/, "", o[k]); print o[k], substr($0, i + 2) } }' >"$T/owners"
    report="$(awk '
      FILENAME == ARGV[1] {ok[$1 " " $2] = 1; next}                # allowed: deb name
      FILENAME == ARGV[2] {cand[$1] = cand[$1] " " $2; next}       # cands: soname path
      FILENAME == ARGV[3] {own[$2] = own[$2] " " $1; next}         # owners: pkg path
      {                                                            # needed: deb bin soname
        deb = $1; bin = $2; so = $3; count[deb]++
        if (!(so in cand)) { print "FAIL: " deb ": " bin " needs " so ", not found on this host (ldconfig -p)"; next }
        n = split(cand[so], c, " "); pk = ""; good = ((deb " " so) in ok)  # virtual, e.g. liblapack.so.3
        for (i = 1; i <= n; i++) if (c[i] in own) {
          m = split(own[c[i]], o, " ")
          for (j = 1; j <= m; j++) { if (index(" " pk " ", " " o[j] " ") == 0) pk = pk " " o[j]; if ((deb " " o[j]) in ok) good = 1 }
        }
        if (pk == "") print "FAIL: " deb ": " bin " needs " so " (" c[2] "), which no package owns"
        else if (!good) print "FAIL: " deb ": " bin " needs " so " from" pk ", which is not in Depends"
      }
      END { for (d in count) print "count " d " " count[d] }' "$T/allowed" "$T/cands" "$T/owners" "$T/needed")"
    while read -r line; do
      case "$line" in
        FAIL:*) echo "$line"; FAILS=$((FAILS + 1));;
      esac
    done <<<"$report"
    for c in "${!DEB[@]}"; do
      name="$(basename "${DEB[$c]}")"
      grep -q "^FAIL: $name:" <<<"$report" && continue
      n="$(awk -v d="$name" '$1 == d' "$T/needed" | awk '{print $3}' | sort -u | wc -l)"
      [ "$(dpkg-deb -f "${DEB[$c]}" Architecture)" = "$host_arch" ] \
        && ok "$name: $n NEEDED libraries, all from packages in Depends"
    done
  fi
fi

phase "done"
if [ "$FAILS" != 0 ]; then
  echo "test_deploy: $FAILS failure(s)"
  exit 1
fi
echo "test_deploy: all checks passed"
