#!/usr/bin/env bash
# Certificates for a run across hosts: one certificate authority, and a certificate and key per
# host signed by it. The bridges' TLS lets in only a peer whose certificate this authority
# signed, and checks a listening host's certificate against the address it is reached at.
#
#   deploy/make-certs.sh DIR HOST[@ADDRESS[,ADDRESS...]] ...
#   deploy/make-certs.sh deploy/certs vision-pc recognizer@192.168.10.2
#
# writes DIR/ca.pem and DIR/ca.key (made once: an existing authority is reused, so hosts can be
# added later), and DIR/HOST.pem and DIR/HOST.key for each HOST: the names the committed
# config's [net] gives (certificate = "deploy/certs/{host}.pem"). A host that listens needs
# the addresses the others connect to (its IPs or DNS names). Copy ca.pem and a host's own two
# files to that host; ca.key stays with whoever adds hosts. Keys are EC P-256, certificates
# valid for 825 days. Needs openssl.
set -euo pipefail

if [ $# -lt 2 ]; then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "make-certs: openssl is needed (apt-get install openssl)" >&2; exit 1; }
dir=$1; shift
mkdir -p "$dir"
umask 077
days=825

if [ ! -f "$dir/ca.pem" ]; then
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$dir/ca.key" 2>/dev/null
  openssl req -x509 -new -key "$dir/ca.key" -sha256 -days "$days" -subj "/CN=seeker run CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -out "$dir/ca.pem"
  echo "make-certs: a new authority, $dir/ca.pem" >&2
fi

for spec in "$@"; do
  host=${spec%%@*}
  addresses=; [ "$spec" != "$host" ] && addresses=${spec#*@}
  case "$host" in
    ''|*[!A-Za-z0-9._-]*) echo "make-certs: host name $host: expected letters, digits, '.', '-' or '_'" >&2; exit 2 ;;
  esac
  san="DNS:$host"
  IFS=, read -ra list <<< "$addresses"
  for a in "${list[@]}"; do
    if [[ $a =~ ^[0-9.]+$ || $a == *:* ]]; then san="$san,IP:$a"; else san="$san,DNS:$a"; fi
  done
  ext=$(mktemp)
  printf '%s\n' "basicConstraints=critical,CA:FALSE" "keyUsage=critical,digitalSignature" \
    "extendedKeyUsage=serverAuth,clientAuth" "subjectAltName=$san" > "$ext"
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$dir/$host.key" 2>/dev/null
  openssl req -new -key "$dir/$host.key" -subj "/CN=$host" -out "$dir/$host.csr"
  openssl x509 -req -in "$dir/$host.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
    -CAcreateserial -days "$days" -sha256 -extfile "$ext" -out "$dir/$host.pem" 2>/dev/null
  rm -f "$dir/$host.csr" "$ext"
  echo "make-certs: $dir/$host.pem ($san)" >&2
done
