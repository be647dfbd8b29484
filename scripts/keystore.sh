#!/bin/sh
# A DDS Security keystore as SROS2 (`ros2 security create_keystore` / `create_enclave`) lays it
# out, made with openssl alone: one CA (prime256v1 ECDSA, keys as PKCS#8 PEM as SROS2 writes them) as the identity and the permissions CA,
# the domain's governance signed by it, and per enclave a key, a certificate the CA signed
# (subject CN=<enclave>), and permissions signed by it.
#
#   scripts/keystore.sh KEYSTORE [ENCLAVE:POLICY ...]
#
# Default enclaves: /rung/assist, /rung/auto and /rung/sim (the nodes: every topic),
# /rung/operator (may publish the confirmation, clicks, pixels and hook goals, and read what the
# nodes publish) and /rung/viewer (may only read: its confirmations are refused). POLICY is one
# of security/permissions/*.xml (node, operator, viewer). The governance is
# security/governance.xml: no unauthenticated participant joins, discovery and data are
# encrypted, every topic's reading and writing is access-controlled. A participant takes
# KEYSTORE/enclaves/<enclave> (the files RustDDS and SROS2 read: identity_ca.cert.pem,
# cert.pem, key.pem, permissions_ca.cert.pem, governance.p7s, permissions.p7s).
set -eu
if [ "$#" -lt 1 ]; then
    echo "usage: scripts/keystore.sh KEYSTORE [ENCLAVE:POLICY ...]" >&2
    exit 2
fi
command -v openssl > /dev/null || { echo "keystore: openssl is not installed (apt-get install openssl)" >&2; exit 1; }
here=$(cd "$(dirname "$0")/.." && pwd)
ks=$1
shift
if [ "$#" -eq 0 ]; then
    set -- /rung/assist:node /rung/auto:node /rung/sim:node /rung/operator:operator /rung/viewer:viewer
fi
mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
umask 077
if [ ! -f "$ks/private/ca.key.pem" ]; then
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$ks/private/ca.key.pem"
    openssl req -x509 -new -key "$ks/private/ca.key.pem" -out "$ks/public/ca.cert.pem" -days 3650 \
        -subj "/CN=rung_keystore_ca" -sha256 2> /dev/null
fi
umask 022
for role in identity permissions; do
    cp "$ks/public/ca.cert.pem" "$ks/public/${role}_ca.cert.pem"
    cp "$ks/private/ca.key.pem" "$ks/private/${role}_ca.key.pem"
done
sign() { # in out
    openssl smime -sign -in "$1" -text -out "$2" -signer "$ks/public/ca.cert.pem" -inkey "$ks/private/ca.key.pem"
}
cp "$here/security/governance.xml" "$ks/enclaves/governance.xml"
sign "$ks/enclaves/governance.xml" "$ks/enclaves/governance.p7s"
now=$(date -u +%Y-%m-%dT%H:%M:%S)
for spec in "$@"; do
    enclave=${spec%%:*} policy=${spec#*:}
    template=$here/security/permissions/$policy.xml
    [ -f "$template" ] || { echo "keystore: no policy $policy (security/permissions/$policy.xml)" >&2; exit 1; }
    case $enclave in /*) ;; *) echo "keystore: enclave $enclave: give an absolute name such as /rung/assist" >&2; exit 1 ;; esac
    dir=$ks/enclaves$enclave
    mkdir -p "$dir"
    umask 077
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/key.pem"
    umask 022
    # openssl's -subj separates fields with /: the enclave's own slashes are escaped.
    openssl req -new -key "$dir/key.pem" -out "$dir/req.pem" -subj "/CN=$(echo "$enclave" | sed 's#/#\\/#g')" 2> /dev/null
    openssl x509 -req -in "$dir/req.pem" -CA "$ks/public/ca.cert.pem" -CAkey "$ks/private/ca.key.pem" \
        -out "$dir/cert.pem" -days 3650 -sha256 -set_serial "0x$(openssl rand -hex 8)" 2> /dev/null
    rm -f "$dir/req.pem"
    sed -e "s#@ENCLAVE@#$enclave#g" -e "s#@NOT_BEFORE@#$now#g" "$template" > "$dir/permissions.xml"
    sign "$dir/permissions.xml" "$dir/permissions.p7s"
    cp "$ks/public/identity_ca.cert.pem" "$ks/public/permissions_ca.cert.pem" "$ks/enclaves/governance.p7s" "$dir/"
    echo "enclave $enclave ($policy): $dir"
done
