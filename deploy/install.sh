#!/usr/bin/env bash
# Installs shipcast onboard (deploy/README.md): the binary, the bundled models, the example
# configuration (never over a local one), the systemd unit, the tmpfiles rule and the system
# user. Idempotent: run it again after `git pull && cargo build --release --locked` to update.
#
#   sudo deploy/install.sh              # from the repository root, after the release build
#   DESTDIR=/tmp/root deploy/install.sh # stage into a directory (no user, no systemctl)
#
# It does not start anything: `systemctl enable --now shipcast` is the next step.
set -euo pipefail
cd "$(dirname "$0")/.."

DESTDIR="${DESTDIR:-}"
target="${CARGO_TARGET_DIR:-target}"
bin="$target/release/shipcast"
user=shipcast

say() { printf '%s\n' "$*"; }
die() { printf 'install.sh: %s\n' "$*" >&2; exit 1; }

[ -x "$bin" ] || die "$bin not found: run 'cargo build --release --locked' first"
if [ -z "$DESTDIR" ] && [ "$(id -u)" -ne 0 ]; then
    die "run as root (or set DESTDIR to stage the files)"
fi

# Copies a file if it is missing or different; prints what changed.
put() { # mode source destination
    local mode=$1 src=$2 dst="$DESTDIR$3"
    if [ -f "$dst" ] && cmp -s "$src" "$dst"; then
        return 0
    fi
    install -D -m "$mode" "$src" "$dst"
    say "installed $3"
}

say "== binary"
put 0755 "$bin" /usr/local/bin/shipcast

say "== models"
for model in config/models/*/; do
    name=$(basename "$model")
    for f in "$model"*; do
        [ -f "$f" ] && put 0644 "$f" "/usr/local/share/shipcast/models/$name/$(basename "$f")"
    done
done

say "== Foxglove layout"
put 0644 deploy/foxglove-layout.json /usr/local/share/shipcast/foxglove-layout.json

say "== configuration"
for name in shipcast ingest; do
    c=/etc/shipcast/$name.toml
    if [ ! -f "$DESTDIR$c" ]; then
        put 0644 "deploy/$name.toml" "$c"
    elif ! cmp -s "deploy/$name.toml" "$DESTDIR$c"; then
        # A local configuration is never overwritten; the new example goes beside it.
        put 0644 "deploy/$name.toml" "$c.example"
        say "kept the local $c (compare with $c.example)"
    fi
done
conf=/etc/shipcast/shipcast.toml

say "== systemd unit, tmpfiles rule, install page"
put 0644 deploy/shipcast.service /etc/systemd/system/shipcast.service
put 0644 deploy/shipcast-ingest.service /etc/systemd/system/shipcast-ingest.service
put 0644 docs/sensors.md /usr/local/share/doc/shipcast/docs/sensors.md
put 0644 deploy/shipcast-tmpfiles.conf /etc/tmpfiles.d/shipcast.conf
put 0644 deploy/README.md /usr/local/share/doc/shipcast/README.md

if [ -n "$DESTDIR" ]; then
    say "staged into $DESTDIR (no user created, systemd not told)"
    exit 0
fi

say "== user"
if ! getent passwd "$user" >/dev/null; then
    useradd --system --user-group --home-dir /var/lib/shipcast --no-create-home \
        --shell /usr/sbin/nologin --comment "shipcast forecasting daemon" "$user"
    say "created system user $user"
fi

# The configuration must parse before systemd is told about it.
/usr/local/bin/shipcast serve --config "$conf" --print-config >/dev/null \
    || die "$conf does not load (see the error above)"
/usr/local/bin/shipcast ingest --config /etc/shipcast/ingest.toml --print-config >/dev/null \
    || die "/etc/shipcast/ingest.toml does not load (see the error above)"

if [ -d /run/systemd/system ]; then
    systemctl daemon-reload
    systemd-tmpfiles --create /etc/tmpfiles.d/shipcast.conf
    if systemctl is-active --quiet shipcast; then
        say "shipcast is running: 'systemctl restart shipcast' to run the new files"
    else
        say "next: systemctl enable --now shipcast (and shipcast-ingest once /etc/shipcast/ingest.toml names the ship's sensors and datum)"
    fi
else
    say "systemd is not running here: files installed, nothing started"
fi
