"""The benchmark (`make bench`, `make hil-bench`): performance figures of the real firmware,
measured in simavr (bench/README.md; the benchmark's C programs are in bench/)."""
