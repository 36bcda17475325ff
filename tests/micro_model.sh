# Sourced by the shell tests that train: a temp directory removed on exit,
# ok/bad counters, and the micro MILE model (a few thousand parameters) that
# trains in seconds on a micro dataset.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1"; fail=$((fail + 1)); }
micro=(--preset tiny --set image.height=40 --set image.width=104 --set sequence.length=3 --set batch_size=2
  --set encoder.widths=[8,8,16,16] --set encoder.features=8 --set route.widths=[4,4,8,8] --set route.features=4
  --set compress.widths=[8,8,16,16] --set embedding=16 --set rssm.hidden=16 --set rssm.state=8 --set rssm.action_latent=4
  --set bev_decoder.widths=[16,16,8,8,8,8,8] --set policy.widths=[16,16,16])
