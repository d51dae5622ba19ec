"""The result of one contract check, and the report of a run of them (lines, summary, JSON)."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Callable, Dict, List, Sequence

__all__ = ["CheckResult", "result", "guarded", "summary", "as_json"]


@dataclass
class CheckResult:
    """One check: ``status`` is ``"pass"``, ``"fail"`` or ``"skip"``; ``detail`` says what was seen or why skipped."""

    name: str
    status: str
    detail: str = ""
    problems: List[str] = field(default_factory=list)

    def line(self) -> str:
        return f"[{self.status.upper():4}] {self.name:<19} {self.detail}"


def result(name: str, problems: List[str], ok_detail: str) -> CheckResult:
    """A failed check showing the first of ``problems`` (and how many more), or a pass saying ``ok_detail``."""
    if problems:
        more = f" (+{len(problems) - 1} more)" if len(problems) > 1 else ""
        return CheckResult(name, "fail", problems[0] + more, list(problems))
    return CheckResult(name, "pass", ok_detail)


def guarded(name: str, body: Callable[[], CheckResult]) -> CheckResult:
    """``body()``; an exception it raises is a failed check, not a crash of the checker."""
    try:
        return body()
    except Exception as exc:  # noqa: BLE001 - an FMU that misbehaves fails its check
        return CheckResult(name, "fail", f"{type(exc).__name__}: {exc}", [str(exc)])


def summary(results: Sequence[CheckResult]) -> str:
    n = {s: sum(r.status == s for r in results) for s in ("pass", "fail", "skip")}
    return f"{n['pass']} passed, {n['fail']} failed, {n['skip']} skipped"


def as_json(path, results: Sequence[CheckResult]) -> Dict[str, object]:
    return {"fmu": str(path), "passed": not any(r.status == "fail" for r in results),
            "summary": summary(results), "checks": [asdict(r) for r in results]}
