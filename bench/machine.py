"""One line about the machine a benchmark ran on: CPU model, cores and vector width.

Timings from machines with and without AVX-512 differ most for vectorised peers (DrJit runs
16 lanes with it, 8 without), so every benchmark prints this beside its figures.
"""
from __future__ import annotations

import os
import platform


def describe() -> str:
    """``'AMD EPYC, 2 cores, AVX-512: no'`` (Linux's /proc/cpuinfo; the platform's name elsewhere)."""
    model, flags = platform.processor() or platform.machine(), ""
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and model in ("", platform.machine(), platform.processor()):
                    model = value.strip()
                elif key.strip() == "flags":
                    flags = value
                    break
    except OSError:
        pass
    vector = ", AVX-512: yes" if " avx512f" in flags else (", AVX-512: no" if flags else "")
    return f"{model}, {os.cpu_count()} cores{vector}"


if __name__ == "__main__":
    print(describe())
