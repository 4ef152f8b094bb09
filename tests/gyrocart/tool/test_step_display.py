"""`step` without --png draws a window: on a machine with no display it says so
before anything is sent - no step applied, no results printed, then "no display"
(it once recorded the step, printed its numbers and only then exited 2)."""


def test_step_without_a_display_refuses_before_the_step(gyrocart, device, tmp_path, monkeypatch):
    for var in ("DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    d = device("--state", "3")                      # balancing: a step would be applied
    log = tmp_path / "step.csv"
    status, out, err = gyrocart("--port", d.port, "step", "--m2", "20", "--pre", "0.2",
                                "--duration", "0.2", "--log", log)
    lines = [l for l in err.splitlines() if l.strip()]
    assert status == 2 and len(lines) == 1 and "use --png" in lines[0], err
    assert out == "" and not log.exists()
    assert d.stop() == []          # no telemetry period set: the cart was not even asked
