#!/usr/bin/env bash
# docs/messages.md embeds the output of `sage-topic list --markdown` between
# markers; fail when the doc and the code's topic table disagree.
# Usage: check_messages_doc.sh SAGE_TOPIC_BINARY DOC
set -eu
bin="$1"; doc="$2"
want=$("$bin" list --markdown)
have=$(sed -n '/<!-- topic-table:begin -->/,/<!-- topic-table:end -->/p' "$doc" | sed '1d;$d')
if [ "$want" != "$have" ]; then
  echo "docs/messages.md is out of date with the topic table in components/transport/topics.h." >&2
  echo "Regenerate the block between the topic-table markers with: build/bin/sage-topic list --markdown" >&2
  diff <(echo "$want") <(echo "$have") >&2 || true
  exit 1
fi
echo "docs/messages.md matches the topic table ($(echo "$want" | grep -c '^| `rt/') topics)"
