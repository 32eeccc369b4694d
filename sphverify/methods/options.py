"""Method options, each declared once: name, default, help, valid values, when it applies.

A method family lists its options as :class:`Option` declarations in an :class:`OptionTable`.
Everything else derives from that one table: the defaults, the typed parsing of ``--option``
strings, the validation of choices and ranges, the ``sphverify options`` listing, and which
options enter a run's record and store key (only those that apply to the chosen set-up: the
step fraction ``cfl`` of an explicit integrator is not part of an implicit run).

An option set to other than its default where it does not apply is refused by name: it would be
recorded with the run while changing nothing.

Examples
--------
>>> table = OptionTable((
...     Option("integrator", "euler", "time integrator", choices=("euler", "implicit")),
...     Option("cfl", 0.4, "fraction of the explicit step limit", low=0.0, low_open=True,
...            applies=lambda o: o["integrator"] == "euler", when="integrator = euler"),
... ))
>>> table.resolve("method 'demo'", {"cfl": "0.2"})
{'integrator': 'euler', 'cfl': 0.2}
>>> table.applicable({"integrator": "implicit", "cfl": 0.4})
{'integrator': 'implicit'}
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

__all__ = ["Option", "OptionTable"]


def _always(options: Mapping[str, Any]) -> bool:
    return True


@dataclass(frozen=True)
class Option:
    """One method option.

    Attributes
    ----------
    name : the option's name (``--option name=value``).
    default : its default; its type is the option's type (a string option whose values may
        also be numbers, such as ``q_floor = "auto"``, checks its numbers in the family's
        ``check``).
    help : one line saying what it sets, with its unit where it has one.
    choices : the valid values of a choice (empty: any value of the type).
    low, high : the valid range of a number (``None``: unbounded on that side); ``low_open``
        and ``high_open`` exclude the end point. A float must be finite unless its default
        is not.
    applies : ``applies(options) -> bool`` on the resolved options: whether the chosen set-up
        reads this option.
    when : the condition ``applies`` tests, in words (for messages and ``sphverify options``).
    values : the valid values in words where neither ``choices`` nor a range says them
        (``"auto | [0, 1)"``), for ``sphverify options``.
    shapes_result : False for an option that changes how a run is shown, never its numbers
        (a progress bar): it is not part of the run's record or store key.
    """

    name: str
    default: Any
    help: str
    choices: tuple = ()
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    applies: Callable[[Mapping[str, Any]], bool] = _always
    when: str = ""
    values: str = ""
    shapes_result: bool = True

    @property
    def kind(self) -> str:
        return type(self.default).__name__

    def valid(self) -> str:
        """The valid values in words: ``a | b``, ``(0, 1]``, or the type."""
        if self.values:
            return self.values
        if self.choices:
            return " | ".join(str(c) for c in self.choices)
        if self.low is None and self.high is None:
            return self.kind
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        opening = "(" if self.low_open or self.low is None else "["
        closing = ")" if self.high_open or self.high is None else "]"
        return f"{opening}{low}, {high}{closing}"

    def parse(self, owner: str, value: Any) -> Any:
        """``value`` converted to the option's type and checked against its valid values."""
        value = _coerce(owner, self.name, value, self.default)
        if self.choices and value not in self.choices:
            raise ValueError(f"{owner} option {self.name!r} must be one of {self.choices}, "
                             f"got {value!r}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            below = self.low is not None and (value < self.low
                                              or (self.low_open and value == self.low))
            above = self.high is not None and (value > self.high
                                               or (self.high_open and value == self.high))
            if below or above or math.isnan(value):
                raise ValueError(f"{owner} option {self.name!r} must lie in {self.valid()}, "
                                 f"got {value!r}")
        return value


def _coerce(owner: str, key: str, value: Any, default: Any) -> Any:
    # the scene's parameter parser: one parser for strings from the CLI and TOML
    from sphverify.scene import coerce

    return coerce(f"{owner}", key, value, default)


class OptionTable:
    """The options of a method family (or of one scene kind of it), in declaration order."""

    def __init__(self, options: Iterable[Option]):
        self.options = tuple(options)
        self.by_name = {o.name: o for o in self.options}
        if len(self.by_name) != len(self.options):
            raise ValueError("an option is declared twice")

    def __iter__(self):
        return iter(self.options)

    def __contains__(self, name: str) -> bool:
        return name in self.by_name

    def __getitem__(self, name: str) -> Option:
        return self.by_name[name]

    def names(self) -> list[str]:
        return [o.name for o in self.options]

    def defaults(self) -> dict[str, Any]:
        return {o.name: o.default for o in self.options}

    def resolve(self, owner: str, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """``given`` merged into the defaults, each value parsed and checked.

        Unknown names raise ``ValueError`` listing the known ones. Which options apply is
        tested by :meth:`refuse_inapplicable` once the family's own checks have resolved
        derived choices (``"auto"``).
        """
        resolved = self.defaults()
        for key, value in (given or {}).items():
            if key not in self.by_name:
                known = ", ".join(self.names()) or "none"
                raise ValueError(f"{owner} has no option {key!r}; its options are: {known}")
            resolved[key] = self.by_name[key].parse(owner, value)
        return resolved

    def refuse_inapplicable(self, owner: str, options: Mapping[str, Any]) -> None:
        """A ``ValueError`` naming an option set to other than its default where the chosen
        set-up does not read it."""
        for option in self.options:
            if option.name in options and not option.applies(options) \
                    and options[option.name] != option.default:
                raise ValueError(f"{owner} option {option.name!r} = {options[option.name]!r} "
                                 f"has no effect here: it applies only when {option.when}; "
                                 f"leave it at {option.default!r}")

    def applicable(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """The options the chosen set-up reads: a run's record and store key."""
        return {k: v for k, v in options.items() if k not in self.by_name
                or (self.by_name[k].shapes_result and self.by_name[k].applies(options))}

    def rows(self) -> list[dict[str, Any]]:
        """One row per option: name, type, default, valid values, when it applies, help."""
        return [{"option": o.name, "type": o.kind, "default": o.default, "valid": o.valid(),
                 "applies": (o.when or "always") if o.shapes_result else "display only",
                 "help": o.help} for o in self.options]
