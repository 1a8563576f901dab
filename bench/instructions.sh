#!/bin/sh
# Instructions per call of the core's hot paths, counted by valgrind's callgrind: stable on a noisy
# machine where timings are not. Each count is (instructions of 2N calls - those of N calls) / N, so
# start-up is not counted. Run from the repository root:  sh bench/instructions.sh [N]
set -e
n=${1:-20000}
cargo build -q --release -p armlab-core --example timing
bin=target/release/examples/timing
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for op in fk jacobian rnea plain_rnea gravity crba aba simulate simulate_rk4; do
    a=$(count "$op" "$n")
    b=$(count "$op" $((2 * n)))
    unit=call
    case $op in simulate*) unit="step (one 1 ms step of the 5 s PD run)" ;; esac
    echo "$op: $(((b - a) / n)) instructions per $unit"
done
