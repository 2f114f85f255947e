#!/usr/bin/env bash
# The README's first command as on a fresh Debian 12 machine: a new bookworm root from Debian's
# archive (mmdebstrap, variant important: what a fresh install has), this checkout's HEAD cloned
# into it, and `time bash deploy/main-job.sh` run there as root, with nothing from the host (no
# ccache, no apt cache). Needs root and mmdebstrap. The root is kept in DIR (default: a new one
# under /var/tmp) for a look afterwards; /proc, /dev (and /dev/pts, for apt's log) and /sys are
# bound into it for the run only.
#   sudo bash deploy/fresh-main-job.sh [DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$(mktemp -d /var/tmp/dfgap-fresh.XXXXXX)}
archive=http://deb.debian.org
mmdebstrap --variant=important bookworm "$dir" "deb $archive/debian bookworm main" \
  "deb $archive/debian bookworm-updates main" "deb $archive/debian-security bookworm-security main"
git clone -q "$root" "$dir/root/dfgap-edge"

mounted=()
# Unmounts what was bound, the last first, however the run ends.
unmount() { for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount "${mounted[i]}"; done; }
trap unmount EXIT
for m in proc dev dev/pts sys; do
  mount --bind "/$m" "$dir/$m"
  mounted+=("$dir/$m")
done
echo "fresh-main-job: in $dir; load: $(uptime)"
chroot "$dir" /usr/bin/env -i HOME=/root LANG=C.UTF-8 PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
  bash -c 'cd /root/dfgap-edge && time bash deploy/main-job.sh'
echo "fresh-main-job: done; load: $(uptime)"
