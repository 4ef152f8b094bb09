"""Hardware-in-the-loop: the real firmware on simavr (hil/), the plant in Python, in lockstep.

    harness.Harness   the C harness process and its wire protocol
    runner.Runner     one run of a scenario; returns a runner.Run
    scenario          scenario files (hil/scenarios/*.toml)
    results, outputs  criteria and summary; CSV, PNG, VCD, JSON
    cli               the `gyrocart sim` command
"""
