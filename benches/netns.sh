# Sourced by the bench scripts: two hosts of this machine for a split run, network namespaces
# $host_a and $host_b joined by a veth pair, host A at 10.78.0.1 and host B at 10.78.0.2
# (iproute2, installed where missing; needs root). `hosts_up` makes them, `hosts_down` removes
# them (also on exit); `on_a` / `on_b` run a command on one of them.
command -v ip >/dev/null || { apt-get update -qq && apt-get install -y -qq iproute2 >/dev/null; }
host_a=seekerbenchA$$
host_b=seekerbenchB$$
addr_a=10.78.0.1
addr_b=10.78.0.2
hosts_up() {
  ip netns add "$host_a"
  ip netns add "$host_b"
  ip link add "sbva$$" type veth peer name "sbvb$$"
  ip link set "sbva$$" netns "$host_a"
  ip link set "sbvb$$" netns "$host_b"
  ip -n "$host_a" addr add "$addr_a/24" dev "sbva$$"
  ip -n "$host_b" addr add "$addr_b/24" dev "sbvb$$"
  for ns_dev in "$host_a sbva$$" "$host_b sbvb$$"; do
    set -- $ns_dev
    ip -n "$1" link set "$2" up
    ip -n "$1" link set lo up
  done
}
hosts_down() {
  # Deleting a namespace deletes its end of the link, and with it the pair.
  ip netns del "$host_a" 2>/dev/null || true
  ip netns del "$host_b" 2>/dev/null || true
}
# On exit: the hosts, and the hogs of benches/hogs.sh where it was sourced too.
trap 'hosts_down; if declare -F stop_hogs >/dev/null; then stop_hogs; fi' EXIT
on_a() { ip netns exec "$host_a" "$@"; }
on_b() { ip netns exec "$host_b" "$@"; }
