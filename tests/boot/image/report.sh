#!/bin/bash
# The boot test's reporter in the guest (dfgap-boot-report.service, in the test image only): on
# the second serial port, which the host's test reads and writes, it prints the service's
# systemd state each time it changes and runs the host's commands: `stop` (SIGSTOP to the main
# process, as a hang would), `journal` (the unit's log), `board` (the test drivers loaded at
# boot and the gpio-sim chip's lines), `purge` (dpkg --purge of the package under the running
# systemd, then what of it is left), `poweroff`.
set -u
tty=/dev/ttyS1
stty -F "$tty" raw -echo 115200
exec 3<>"$tty"
say() { printf 'BOOT: %s\n' "$*" >&3; }
state() {
  systemctl show -p ActiveState,SubState,Result,NRestarts,MainPID,StatusText dfgap-edge.service |
    sort | tr '\n' '|'
}
say "reporter up $(cut -d' ' -f1 /proc/uptime)"
last=""
# What came of a command line before a read timed out: bash's read -t keeps a partial line in
# its variable, and a line split across two reads (a loaded host: "p", then "urge") must not lose
# its start.
pending=""
while :; do
  if read -r -t 1 part <&3; then
    cmd=$pending$part
    pending=""
    case "$cmd" in
      stop)
        pid=$(systemctl show -p MainPID --value dfgap-edge.service)
        if [ "${pid:-0}" -gt 0 ] && kill -STOP "$pid"; then say "stopped $pid"; else say "stop failed (MainPID ${pid:-none})"; fi ;;
      journal) journalctl -b -u dfgap-edge.service --no-pager -o short-monotonic | tail -n 80 | sed 's/^/BOOT: journal /' >&3 ;;
      board)
        sim=/sys/kernel/config/gpio-sim/dfgap
        chip=none
        [ "$(cat "$sim/live" 2>/dev/null)" = 1 ] && chip=$(cat "$sim/bank0/chip_name")
        say "board modules=$(lsmod | awk 'NR > 1 { print $1 }' | grep -xE 'vivid|gpio_sim|irq_sim|configfs' | sort | paste -sd,)" \
          "video0=$(cat /sys/class/video4linux/video0/name 2>/dev/null || echo none)" \
          "gpio=$chip:$( [ -c "/dev/$chip" ] && cat "$sim"/bank0/line*/name | paste -sd,)" ;;
      purge)
        out=$(dpkg --purge dfgap-edge 2>&1); rc=$?
        [ "$rc" -eq 0 ] || printf '%s\n' "$out" | sed 's/^/BOOT: dpkg /' >&3
        left=()
        for f in /usr/bin/dfgap-edge /usr/share/dfgap-edge /etc/dfgap-edge /lib/systemd/system/dfgap-edge.service \
                 /etc/systemd/system/multi-user.target.wants/dfgap-edge.service /lib/udev/rules.d/60-dfgap-edge-gpio.rules \
                 /var/lib/dfgap-edge /var/log/dfgap-edge /usr/share/doc/dfgap-edge; do
          [ -e "$f" ] || [ -L "$f" ] && left+=("$f")
        done
        getent passwd dfgap-edge >/dev/null && left+=(user)
        process=$(pgrep -x dfgap-edge >/dev/null && echo running || echo none)
        say "purge rc=$rc process=$process unit=$(systemctl show -p LoadState --value dfgap-edge.service)" \
          "left=$( ((${#left[@]})) && (IFS=,; echo "${left[*]}") || echo none)" ;;
      poweroff) say "poweroff"; systemctl poweroff; exit 0 ;;
      "") ;;
      *) say "unknown command $cmd" ;;
    esac
  elif [ $? -gt 128 ]; then
    pending=$pending$part
  fi
  now=$(state)
  if [ "$now" != "$last" ]; then say "state $(cut -d' ' -f1 /proc/uptime) $now"; last=$now; fi
done
