#!/usr/bin/env bash
# Prints the ThreadSanitizer reports (from the log files given) whose access
# is in laminate's own code: frame #0 or #1 of the first stack in one of the
# project's source folders. Debian's gRPC, Protobuf and Abseil are not built
# with -fsanitize=thread, so TSan cannot see their synchronisation and
# reports races on every buffer they hand between threads (its own frames,
# or gRPC/Protobuf header code inlined into ours); those are not counted.
# Exit status 1 when any report is counted.
root=$(cd "$(dirname "$0")/../.." && pwd)
awk -v root="$root" '
  /^WARNING: ThreadSanitizer/ { report = $0 "\n"; frames = 0; ours = 0; inreport = 1; next }
  inreport && /^SUMMARY:/ { report = report $0 "\n"; if (ours) { printf "%s", report; found = 1 } inreport = 0; next }
  inreport {
    report = report $0 "\n"
    if ($1 ~ /^#[0-9]+$/ && frames < 2) {
      frames++
      # ccache with base_dir writes source paths relative to the build
      # folder (../server/...), a plain build absolute ones: both are ours.
      if ((index($0, root "/") || $0 ~ / (\.\.\/)+[a-z_]+\//) && $0 !~ /build-[a-z]+\/proto\// &&
          $0 ~ /\/(server|worker|client|proto_convert|solver|tests|bench)\//) ours = 1
    }
    if ($0 ~ /^  (Previous|Location|Mutex|Thread)/) frames = 2
  }
  END { exit found ? 1 : 0 }
' "$@"
