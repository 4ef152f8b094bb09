"""The one harness client (gyrocart.hil.harness.Harness) never blocks on the harness's
stderr: a harness that writes far more than a pipe holds (64 KiB on Linux) before its
hello and with every reply still runs in lockstep, and what it wrote stays readable."""

import subprocess
import sys
import textwrap

# A stand-in for gyrocart-hil that speaks the lockstep protocol (hil/hil_proto.h) and
# writes 256 KiB to stderr before its hello and 128 KiB with every reply.
FAKE = textwrap.dedent('''
    import struct, sys
    from gyrocart.hil import harness as H
    out, inp, err = sys.stdout.buffer, sys.stdin.buffer, sys.stderr.buffer
    err.write(b"x" * (256 << 10)); err.flush()
    out.write(H.HELLO.pack(b"GCH1", H.PROTO_VERSION, 16000000, 0, 0)); out.flush()
    cycle = 0
    while True:
        hdr = inp.read(H.STEP_HDR.size)
        if len(hdr) < H.STEP_HDR.size:
            break
        magic, cycles, _, _, _, nt, ng, nw, nu, npk = H.STEP_HDR.unpack(hdr)
        if magic == b"QUIT":
            err.write(b"quit\\n"); err.flush()
            break
        inp.read((nt + ng + nw) * H.SAMPLE.size + nu * H.UART_BYTE.size + npk * H.POKE.size)
        err.write(b"y" * (128 << 10)); err.flush()
        cycle += cycles
        out.write(H.STEP_OUT.pack(b"DONE", cycle, 0, 0, 0, 799, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                  0xFFFFFFFF, 0, 0, 0))
        out.flush()
''')

CLIENT = textwrap.dedent('''
    import sys
    from gyrocart.hil.harness import Harness
    with Harness(sys.argv[2], binary=sys.argv[1], pin=False) as h:
        for _ in range(4):
            r = h.step(16000)
            assert r.alive and r.cycle == h.ideal
    err = h.close()
    assert err.startswith("x" * (256 << 10)) and err.count("y") == 4 * (128 << 10), len(err)
    assert err.endswith("quit\\n")
    print("ok")
''')


def test_a_chatty_harness_does_not_block_the_client(tmp_path):
    fake = tmp_path / "chatty-hil"
    fake.write_text("#!%s\n%s" % (sys.executable, FAKE))
    fake.chmod(0o755)
    elf = tmp_path / "fw.elf"
    elf.write_bytes(b"\x7fELF")          # only checked to exist: the stand-in ignores it
    # in a child process with a timeout: a client that blocks would hang this test forever
    p = subprocess.run([sys.executable, "-c", CLIENT, str(fake), str(elf)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr[-2000:]
