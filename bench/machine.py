"""What every benchmark's JSON records of where and when it was measured."""
from __future__ import annotations

import os
import platform
import time


def stamp() -> dict[str, str]:
    """{"machine": host (CPUs, processor), "date_utc": now}."""
    return {"machine": f"{platform.node()} ({os.cpu_count()} CPUs, {platform.processor() or platform.machine()})",
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
