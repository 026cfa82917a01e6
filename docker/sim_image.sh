#!/usr/bin/env bash
# Build and run the PRPD simulation image end to end (docs/ros.md, "Docker images"). Not part of CI.
set -euo pipefail

usage() {
    cat <<'EOF'
usage: docker/sim_image.sh [options]

Builds the simulation image (docker/Dockerfile.sim) and runs it end to end:
  1. starts dockerd if no daemon answers (dockerd --storage-driver=vfs --iptables=false --bridge=none,
     under nice; log /tmp/docker-dockerd.log);
  2. builds the base image from Debian's packages if it is missing (debootstrap --variant=minbase + docker import);
  3. builds the sim image with BuildKit and --network host; the machine's pip configuration goes in as build
     secrets (written by docker/pip_build_config.py into the git-ignored docker/.pip-build/, removed after
     the build; it also serves the local wheel folders on 127.0.0.1 while the build runs);
  4. runs the default ROS tests in a container (pytest -m "not slow" tests/ros);
  5. runs `prpd ros eval` with --bags in a container, reads the bags back with rosbags in the container,
     copies them out with docker cp and prints a summary.
Containers run with --network none (their own loopback: DDS discovery stays inside) and a 2 GB /dev/shm
(Fast DDS shared memory); a named volume keeps their ~/.cache (Warp kernels) between runs.

options:
  --base-image NAME   base image tag (default prpd-base:bookworm)
  --image NAME        sim image tag (default prpd-sim:latest)
  --suite SUITE       Debian suite for the base (default bookworm: Python 3.11)
  --mirror URL        Debian mirror (default: debootstrap's own)
  --rebuild-base      rebuild the base image even if it exists
  --no-cache          build the sim image without the build cache
  --skip-build        use the existing sim image
  --skip-tests        do not run the ROS tests
  --skip-eval         do not run prpd ros eval
  --pytest-args ARGS  pytest arguments in the container (default: -m "not slow" tests/ros)
  --policy P          policy for the eval (default builtin:scripted; a host file is mounted read-only)
  --trials N          eval trials (default 2)
  --resolution MM     eval resolution (default 70)
  --chain C           processed | hardware (default processed)
  --out DIR           host folder for the bags, logs and summary (default runs/docker/sim-<time>)
  --fresh-cache       drop the containers' cache volume first (cold Warp kernel compilation)
  -h, --help          this help
EOF
}

die() { echo "sim_image.sh: error: $*" >&2; exit 1; }
log() { echo "[sim_image $(date +%H:%M:%S)] $*"; }

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BASE_IMAGE=prpd-base:bookworm
IMAGE=prpd-sim:latest
SUITE=bookworm
MIRROR=""
REBUILD_BASE=0
NO_CACHE=()
SKIP_BUILD=0
SKIP_TESTS=0
SKIP_EVAL=0
PYTEST_ARGS='-m "not slow" tests/ros'
POLICY=builtin:scripted
TRIALS=2
RESOLUTION=70
CHAIN=processed
OUT=""
FRESH_CACHE=0
CACHE_VOLUME=prpd-sim-cache

need_arg() { [ "$#" -ge 2 ] && [ -n "$2" ] || die "$1 needs a value (see --help)"; }
while [ "$#" -gt 0 ]; do
    case "$1" in
        --base-image) need_arg "$@"; BASE_IMAGE=$2; shift 2 ;;
        --image) need_arg "$@"; IMAGE=$2; shift 2 ;;
        --suite) need_arg "$@"; SUITE=$2; shift 2 ;;
        --mirror) need_arg "$@"; MIRROR=$2; shift 2 ;;
        --rebuild-base) REBUILD_BASE=1; shift ;;
        --no-cache) NO_CACHE=(--no-cache); shift ;;
        --skip-build) SKIP_BUILD=1; shift ;;
        --skip-tests) SKIP_TESTS=1; shift ;;
        --skip-eval) SKIP_EVAL=1; shift ;;
        --pytest-args) need_arg "$@"; PYTEST_ARGS=$2; shift 2 ;;
        --policy) need_arg "$@"; POLICY=$2; shift 2 ;;
        --trials) need_arg "$@"; TRIALS=$2; shift 2 ;;
        --resolution) need_arg "$@"; RESOLUTION=$2; shift 2 ;;
        --chain) need_arg "$@"; CHAIN=$2; shift 2 ;;
        --out) need_arg "$@"; OUT=$2; shift 2 ;;
        --fresh-cache) FRESH_CACHE=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) die "unknown option '$1' (see --help)" ;;
    esac
done
[[ "$TRIALS" =~ ^[1-9][0-9]*$ ]] || die "--trials must be a positive integer, got '$TRIALS'"
case "$CHAIN" in processed|hardware) ;; *) die "--chain must be processed or hardware, got '$CHAIN'" ;; esac
[ "$(id -u)" = 0 ] || die "run as root (dockerd, debootstrap and docker need it)"
command -v docker > /dev/null || die "no docker client on PATH (Debian: apt-get install docker.io)"
command -v python3 > /dev/null || die "python3 is needed on the host (pip configuration for the build)"

cd "$REPO"
OUT=${OUT:-runs/docker/sim-$(date +%Y%m%d-%H%M%S)}
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
SUMMARY="$OUT/summary.txt"
: > "$SUMMARY"
note() { echo "$*" | tee -a "$SUMMARY"; }

TMP_ROOTFS=""
PIPSRV_PID=""
CONTAINERS=()
# The loopback server of the local wheel folders, and the copies of the pip configuration it came with.
stop_pip_server() {
    if [ -n "$PIPSRV_PID" ]; then kill "$PIPSRV_PID" 2> /dev/null || true; wait "$PIPSRV_PID" 2> /dev/null || true; fi
    PIPSRV_PID=""
    rm -rf "$REPO/docker/.pip-build"
}
cleanup() {
    stop_pip_server
    if [ -n "$TMP_ROOTFS" ] && [ -d "$TMP_ROOTFS" ]; then rm -rf --one-file-system "$TMP_ROOTFS"; fi
    for c in "${CONTAINERS[@]}"; do docker rm -f "$c" > /dev/null 2>&1 || true; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- 1. the daemon -----------------------------------------------------------------------------------
if docker info > /dev/null 2>&1; then
    log "docker daemon answers: $(docker info -f '{{.ServerVersion}}, storage {{.Driver}}')"
else
    command -v dockerd > /dev/null || die "no docker daemon answers and dockerd is not installed (apt-get install docker.io)"
    log "starting dockerd --storage-driver=vfs --iptables=false --bridge=none (log /tmp/docker-dockerd.log)"
    nohup nice -n 10 dockerd --storage-driver=vfs --iptables=false --bridge=none >> /tmp/docker-dockerd.log 2>&1 &
    echo $! > /tmp/docker-dockerd.pid
    for _ in $(seq 60); do docker info > /dev/null 2>&1 && break; sleep 1; done
    docker info > /dev/null 2>&1 || die "dockerd did not answer within 60 s: see /tmp/docker-dockerd.log"
    log "dockerd up (pid $(cat /tmp/docker-dockerd.pid))"
fi

# A client that builds with BuildKit (secret mounts): `docker buildx`, or a client with BuildKit built in
# (Debian's docker.io client, /usr/bin/docker). A client >= 23 without the buildx plugin cannot.
BUILD_CLIENT=""
for c in docker /usr/bin/docker; do
    command -v "$c" > /dev/null || continue
    if DOCKER_BUILDKIT=1 "$c" build --help 2>&1 | grep -q -- '--secret'; then BUILD_CLIENT=$c; break; fi
done

# --- 2. the base image -------------------------------------------------------------------------------
BASE_S=0
if [ "$REBUILD_BASE" = 1 ] || ! docker image inspect "$BASE_IMAGE" > /dev/null 2>&1; then
    command -v debootstrap > /dev/null || die "base image $BASE_IMAGE missing and debootstrap is not installed (apt-get install debootstrap)"
    TMP_ROOTFS=$(mktemp -d /tmp/docker-rootfs.XXXXXX)
    log "debootstrap --variant=minbase $SUITE $TMP_ROOTFS $MIRROR"
    t0=$SECONDS
    nice -n 10 debootstrap --variant=minbase "$SUITE" "$TMP_ROOTFS" ${MIRROR:+"$MIRROR"} > "$OUT/debootstrap.log" 2>&1 \
        || die "debootstrap failed: see $OUT/debootstrap.log (last line: $(tail -1 "$OUT/debootstrap.log"))"
    # debootstrap wrote "deb MIRROR SUITE main": add the suite's updates and security archives.
    MIRROR=$(awk '$1 == "deb" {print $2; exit}' "$TMP_ROOTFS/etc/apt/sources.list")
    [ -n "$MIRROR" ] || die "no mirror in the debootstrapped /etc/apt/sources.list"
    {
        echo "deb $MIRROR $SUITE main"
        echo "deb $MIRROR $SUITE-updates main"
        echo "deb ${MIRROR%/debian}/debian-security $SUITE-security main"
    } > "$TMP_ROOTFS/etc/apt/sources.list"
    # Container housekeeping as in Debian's own images: no apt lists, caches or man pages kept.
    rm -rf "$TMP_ROOTFS"/var/lib/apt/lists/* "$TMP_ROOTFS"/var/cache/apt/*.bin "$TMP_ROOTFS"/var/cache/apt/archives/*.deb
    printf 'APT::Install-Recommends "false";\n' > "$TMP_ROOTFS/etc/apt/apt.conf.d/90-no-recommends"
    log "docker import -> $BASE_IMAGE"
    tar -C "$TMP_ROOTFS" --numeric-owner -c . \
        | docker import -c 'CMD ["/bin/bash"]' -c 'ENV LANG=C.UTF-8' -m "debootstrap --variant=minbase $SUITE" - "$BASE_IMAGE" > /dev/null
    rm -rf --one-file-system "$TMP_ROOTFS"; TMP_ROOTFS=""
    BASE_S=$((SECONDS - t0))
    note "base image $BASE_IMAGE built in ${BASE_S} s (debootstrap + import)"
else
    note "base image $BASE_IMAGE present (not rebuilt)"
fi
note "base image size: $(docker image inspect -f '{{.Size}}' "$BASE_IMAGE" | awk '{printf "%.0f MB", $1/1e6}')"

# --- 3. the sim image --------------------------------------------------------------------------------
if [ "$SKIP_BUILD" = 1 ]; then
    docker image inspect "$IMAGE" > /dev/null 2>&1 || die "--skip-build: image $IMAGE does not exist"
    note "sim image $IMAGE: not rebuilt (--skip-build)"
else
    [ -n "$BUILD_CLIENT" ] || die "no docker client here builds with BuildKit (needed for the secret mounts): install the buildx plugin, or Debian's docker.io (its /usr/bin/docker has BuildKit built in)"
    PIPDIR="$REPO/docker/.pip-build"
    log "pip configuration for the build -> $PIPDIR (git-ignored, not in the build context)"
    python3 "$REPO/docker/pip_build_config.py" --out "$PIPDIR" > "$OUT/pip_build_config.log" 2>&1 &
    PIPSRV_PID=$!
    for _ in $(seq 50); do [ -f "$PIPDIR/ready" ] && break; kill -0 "$PIPSRV_PID" 2> /dev/null || break; sleep 0.2; done
    [ -f "$PIPDIR/ready" ] || die "docker/pip_build_config.py failed: $(tail -3 "$OUT/pip_build_config.log")"
    SECRETS=(--secret "id=pipconf,src=$PIPDIR/pip.conf")
    [ -f "$PIPDIR/cert.pem" ] && SECRETS+=(--secret "id=pipcert,src=$PIPDIR/cert.pem")
    [ -f "$PIPDIR/constraints.txt" ] && SECRETS+=(--secret "id=pipconstraints,src=$PIPDIR/constraints.txt")
    log "building $IMAGE with $BUILD_CLIENT (BuildKit, --network host); build log $OUT/build.log"
    t0=$SECONDS
    if ! DOCKER_BUILDKIT=1 "$BUILD_CLIENT" build --network host --progress plain "${NO_CACHE[@]}" \
            -f docker/Dockerfile.sim --build-arg "BASE_IMAGE=$BASE_IMAGE" "${SECRETS[@]}" -t "$IMAGE" . \
            > "$OUT/build.log" 2>&1; then
        tail -30 "$OUT/build.log" >&2
        die "docker build failed: see $OUT/build.log"
    fi
    BUILD_S=$((SECONDS - t0))
    stop_pip_server
    grep -E '^#[0-9]+ [0-9.]+ torch ' "$OUT/build.log" | tail -1 | sed 's/^/  build: /' || true
    note "sim image $IMAGE built in ${BUILD_S} s"
fi
note "sim image size: $(docker image inspect -f '{{.Size}}' "$IMAGE" | awk '{printf "%.2f GB", $1/1e9}')"

if [ "$FRESH_CACHE" = 1 ]; then docker volume rm -f "$CACHE_VOLUME" > /dev/null; fi
RUN_OPTS=(--network none --shm-size 2g -v "$CACHE_VOLUME:/root/.cache" -e ROS_DOMAIN_ID=$((10 + $$ % 200)))
RC=0

# --- 4. the ROS tests --------------------------------------------------------------------------------
if [ "$SKIP_TESTS" = 0 ]; then
    name="prpd-sim-tests-$$"; CONTAINERS+=("$name")
    log "ROS tests in the container: pytest $PYTEST_ARGS (log $OUT/tests.log)"
    t0=$SECONDS
    set +e
    docker run --name "$name" "${RUN_OPTS[@]}" "$IMAGE" \
        bash -c "nice -n 10 python -m pytest -p no:cacheprovider $PYTEST_ARGS" 2>&1 | tee "$OUT/tests.log"
    TEST_RC=${PIPESTATUS[0]}
    set -e
    TEST_S=$((SECONDS - t0))
    docker rm "$name" > /dev/null
    line=$(grep -E '^=+ .*(passed|failed|error).* in [0-9.]+s' "$OUT/tests.log" | tail -1 | tr -d '=' | sed 's/^ *//; s/ *$//')
    note "ROS tests in the container: rc $TEST_RC, ${line:-no pytest summary line} (${TEST_S} s with the container's start)"
    [ "$TEST_RC" = 0 ] || RC=1
fi

# --- 5. prpd ros eval with bags ----------------------------------------------------------------------
if [ "$SKIP_EVAL" = 0 ]; then
    name="prpd-sim-eval-$$"; CONTAINERS+=("$name")
    POLICY_ARG=$POLICY
    MOUNT=()
    if [[ "$POLICY" != builtin:* ]]; then
        [ -f "$POLICY" ] || die "--policy $POLICY: no such file"
        MOUNT=(-v "$(cd "$(dirname "$POLICY")" && pwd)/$(basename "$POLICY"):/policies/$(basename "$POLICY"):ro")
        POLICY_ARG=/policies/$(basename "$POLICY")
    fi
    log "prpd ros eval in the container: $TRIALS trials, policy $POLICY, Δ$RESOLUTION, $CHAIN chain (log $OUT/eval.log)"
    t0=$SECONDS
    set +e
    docker run --name "$name" "${RUN_OPTS[@]}" "${MOUNT[@]}" "$IMAGE" bash -c "
        set -e
        nice -n 10 prpd ros eval --policy '$POLICY_ARG' --resolution '$RESOLUTION' --trials '$TRIALS' \
            --chain '$CHAIN' --bags /out/bags
        echo '--- rosbags read-back (in the container)'
        python docker/check_bags.py /out/bags --trials '$TRIALS'" 2>&1 | tee "$OUT/eval.log"
    EVAL_RC=${PIPESTATUS[0]}
    set -e
    EVAL_S=$((SECONDS - t0))
    rm -rf "$OUT/bags"
    if docker cp "$name:/out/bags" "$OUT/bags" > /dev/null 2>&1; then
        note "bags copied out to $OUT/bags: $(find "$OUT/bags" -name '*.mcap' | wc -l) mcap files, $(du -sh "$OUT/bags" | cut -f1)"
    else
        note "no bags to copy out of the container"
        if [ "$EVAL_RC" = 0 ]; then EVAL_RC=1; fi
    fi
    docker rm "$name" > /dev/null
    check=$(tail -1 "$OUT/eval.log")
    note "prpd ros eval in the container: rc $EVAL_RC in ${EVAL_S} s; read-back: $check"
    if [ -f "$OUT/bags/summary.json" ]; then
        python3 - "$OUT/bags/summary.json" <<'PY' | tee -a "$SUMMARY"
import json, sys
s = json.load(open(sys.argv[1]))
print(f"eval summary: {s.get('successes')}/{s.get('completed')} successes of {s.get('trials')} trials, "
      f"success rate {s.get('success_rate')}, interrupted {s.get('interrupted')}")
for r in s.get("results", []):
    print(f"  trial {r.get('trial')}: {r.get('outcome')}, {r.get('steps')} steps, {r.get('wall_s')} s, "
          f"partial {r.get('partial')}, bag {r.get('bag')}")
PY
    fi
    [ "$EVAL_RC" = 0 ] || RC=1
fi

echo
log "summary (also in $SUMMARY):"
cat "$SUMMARY"
exit "$RC"
