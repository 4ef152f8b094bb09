# PlatformIO pre-script: generate firmware/build/version.h as the Makefile does.
# SCons provides Import and env.
import glob
import os
import subprocess
import sys

Import("env")  # noqa: F821  (SCons builtin)

root = env.subst("$PROJECT_DIR")  # noqa: F821
fw = os.path.join(root, "firmware")
sources = sorted(
    glob.glob(os.path.join(fw, "*.c")) + glob.glob(os.path.join(fw, "*", "*.c"))
    + glob.glob(os.path.join(fw, "*.h")) + glob.glob(os.path.join(fw, "*", "*.h"))
)
subprocess.check_call([
    sys.executable, os.path.join(fw, "tools", "fwversion.py"),
    os.path.join(fw, "build", "version.h"), "platformio " + env.subst("$BUILD_FLAGS"),  # noqa: F821
] + sources)
