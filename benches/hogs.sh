# Sourced by the bench scripts: CPU hogs on both cores (stress-ng --cpu 2, normal priority) for
# the loaded cases. `hogs` starts them for the run's $seconds and a margin; `stop_hogs` ends
# them (also on exit).
command -v stress-ng >/dev/null || { apt-get update -qq && apt-get install -y -qq stress-ng >/dev/null; }
hogs_pid=
hogs() { stress-ng --cpu 2 --timeout $((seconds + 30))s --quiet >/dev/null 2>&1 & hogs_pid=$!; sleep 2; }
stop_hogs() { [ -n "$hogs_pid" ] && { kill "$hogs_pid" 2>/dev/null || true; wait "$hogs_pid" 2>/dev/null || true; }; hogs_pid=; }
trap stop_hogs EXIT
