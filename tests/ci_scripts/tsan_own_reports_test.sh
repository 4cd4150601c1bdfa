#!/usr/bin/env bash
# scripts/ci/tsan_own_reports.sh on hand-written ThreadSanitizer reports: it
# must count a report whose access (frame #0 or #1 of the first stack) is in
# laminate's source, named by an absolute path (a plain build) or by a path
# relative to the build folder (ccache with base_dir), and no other: not
# generated Protobuf code, not gRPC's own frames, not our frames deeper in
# the stack or in the "Previous" access's stack.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
filter=$root/scripts/ci/tsan_own_reports.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

report() {  # report NAME FRAME0 FRAME1 [PREVIOUS_FRAME0]
  cat << R
==================
WARNING: ThreadSanitizer: data race (pid=1)
  Write of size 8 at 0x7b2400010080 by thread T8:
    #0 f0() $2 (laminate-server+0x1)
    #1 f1() $3 (laminate-server+0x2)
    #2 deep() $root/server/grpc/job_service.cc:83 (laminate-server+0x3)

  Previous read of size 8 at 0x7b2400010080 by thread T15:
    #0 g0() ${4:-/usr/include/grpcpp/support/server_callback.h:10} (laminate-server+0x4)
    #1 g1() $root/server/core/job_manager.cc:612 (laminate-server+0x5)

SUMMARY: ThreadSanitizer: data race $2 in $1
==================
R
}

{
  report ours_absolute "$root/server/core/job_manager.cc:612" /usr/include/c++/12/bits/std_function.h:1
  report ours_relative /usr/include/grpcpp/support/server_callback.h:582 ../server/grpc/job_service.cc:58
  report ours_relative_solver ../../solver/thread_pool.cc:40 /usr/include/c++/12/thread:1
  report generated_absolute "$root/build-tsan/proto/laminate/v1/jobs.pb.cc:5769" /usr/include/google/protobuf/message_lite.h:171
  report generated_relative proto/laminate/v1/jobs.pb.cc:5769 /usr/include/google/protobuf/message_lite.h:171
  report grpc_only /usr/include/grpcpp/support/callback_common.h:174 "<null>"
  report ours_only_in_previous /usr/include/grpcpp/support/callback_common.h:174 "<null>" "$root/server/grpc/job_service.cc:230"
} > "$work/tsan.1"

set +e
out=$(bash "$filter" "$work/tsan.1")
status=$?
set -e
[[ $status -eq 1 ]] || fail "exit status $status with reports in our code (want 1)"
counted=$(grep '^SUMMARY' <<< "$out" | awk '{print $NF}' | sort | tr '\n' ' ')
[[ $counted == "ours_absolute ours_relative ours_relative_solver " ]] ||
  fail "counted: '$counted' (want ours_absolute ours_relative ours_relative_solver)"

# Only reports outside our code: nothing counted, exit 0.
{
  report generated_absolute "$root/build-tsan/proto/laminate/v1/jobs.pb.cc:5769" /usr/include/google/protobuf/message_lite.h:171
  report grpc_only /usr/include/grpcpp/support/callback_common.h:174 "<null>"
} > "$work/tsan.2"
out=$(bash "$filter" "$work/tsan.2") || fail "exit status $? with no report in our code (want 0)"
[[ -z $out ]] || fail "printed reports that are not ours: $out"
echo "tsan_own_reports.sh: 3 of 7 reports counted, as expected; 0 of 2 when none is ours"
