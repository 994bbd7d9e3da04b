#!/usr/bin/env bash
# Install WordNet 3.0 from Debian and lay it out as an nltk data directory.
# nltk only reads corpora under its data directories, and wants a `lexnames`
# file beside the database files, which Debian does not ship.
set -euo pipefail
dest=${1:?usage: setup_wordnet.sh DEST}
src=${WORDNET_SRC:-/usr/share/wordnet}  # override to lay out an unpacked copy
if [ ! -f "$src/data.noun" ] || [ ! -f "$src/index.sense" ]; then
  if [ "$(id -u)" = 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq wordnet-base wordnet-sense-index >/dev/null
  else
    echo "WordNet is missing: run 'sudo apt-get install wordnet-base wordnet-sense-index'" >&2
    exit 1
  fi
fi
out="$dest/corpora/wordnet"
mkdir -p "$out"
# Copies, not links: nltk resolves links and refuses files outside its root.
for f in "$src"/*; do [ -f "$f" ] && cp -f "$f" "$out/"; done
# The 45 lexicographer files of WordNet 3.0, numbered as in lexnames(5WN).
names="adj.all adj.pert adv.all noun.Tops noun.act noun.animal noun.artifact noun.attribute
noun.body noun.cognition noun.communication noun.event noun.feeling noun.food noun.group
noun.location noun.motive noun.object noun.person noun.phenomenon noun.plant noun.possession
noun.process noun.quantity noun.relation noun.shape noun.state noun.substance noun.time
verb.body verb.change verb.cognition verb.communication verb.competition verb.consumption
verb.contact verb.creation verb.emotion verb.motion verb.perception verb.possession
verb.social verb.stative verb.weather adj.ppl"
i=0
: > "$out/lexnames"
for n in $names; do
  case $n in adj.*) pos=3 ;; adv.*) pos=4 ;; noun.*) pos=1 ;; verb.*) pos=2 ;; esac
  printf '%02d\t%s\t%d\n' "$i" "$n" "$pos" >> "$out/lexnames"
  i=$((i + 1))
done
