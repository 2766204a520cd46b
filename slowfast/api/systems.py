"""Installed systems, and a system bound to parameter values: what every API call takes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError

if TYPE_CHECKING:
    from ..plugins import Registry
    from ..spec import System


def registry() -> Registry:
    """Every installed plugin, loaded once per process (:func:`slowfast.plugins.registry`)."""
    from ..plugins import registry as loaded

    return loaded()


def systems() -> list[str]:
    """Names of the installed systems (``slowfast list`` shows more)."""
    return sorted(registry().systems)


@dataclass(frozen=True, repr=False)
class BoundSystem:
    """A :class:`~slowfast.spec.System` with every parameter value checked and filled in.

    Made by :func:`system`; every runner takes one. ``params`` holds all parameters
    (defaults included), so a result's provenance names each value it ran with.
    """

    spec: System
    params: dict[str, float] = field(hash=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def d(self) -> int:
        """Fast degrees of freedom that exchange energy with the bar."""
        return self.spec.d

    @property
    def energy(self) -> float:
        """The total energy ``E``."""
        return self.spec.total_energy(self.params)

    @property
    def has_table(self) -> bool:
        """Whether the direct simulation can run it (the plugin supplies a billiard table)."""
        return self.spec.table is not None

    def reachable_range(self) -> tuple[float, float]:
        """The bar positions ``y`` with ``U(y) <= E``."""
        return self.spec.reachable_range(self.params)

    def with_params(self, **params: float) -> BoundSystem:
        """The same system with some parameters changed (the others kept)."""
        return system(self.spec, **{**self.params, **params})

    def table(self) -> Any:
        """The billiard table of the direct simulation (:mod:`slowfast.direct.geometry`),
        its bar in the description's potential (:func:`slowfast.direct.system_table`)."""
        if self.spec.table is None:
            raise ParameterError(f"system {self.name!r} has no billiard table "
                                 "(System.table): it can only be modelled")
        from ..direct.engine import system_table

        return system_table(self.spec, self.params)

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"slowfast.system({self.name!r}{', ' if values else ''}{values})"

    def __str__(self) -> str:
        return str(self.spec)


def system(name: str | System | BoundSystem, /, **params: float) -> BoundSystem:
    """An installed system by name (or a :class:`~slowfast.spec.System`), with ``params``
    overriding its defaults: ``slowfast.system("rob", k=49)``.

    Every value is checked against its parameter's range and the description's
    physics (:meth:`System.resolve`); a mistake raises
    :class:`~slowfast.errors.ParameterError` naming the parameter and its range.
    """
    from ..spec import System

    if isinstance(name, BoundSystem):
        return name.with_params(**params) if params else name
    spec = name if isinstance(name, System) else registry().get(str(name))
    return BoundSystem(spec, spec.resolve(params))


def installed(bound: BoundSystem) -> str:
    """The name under which workers find ``bound`` again (runs are rebuilt by name)."""
    if registry().systems.get(bound.name) != bound.spec:
        raise ParameterError(
            f"system {bound.name!r} is not an installed plugin: model and direct runs rebuild a "
            "system by name in every process, so register it through the slowfast.plugins entry "
            "point (see 'Writing a plugin'); derive() works on any System")
    return bound.name


def overrides(bound: BoundSystem) -> dict[str, float]:
    """Only the parameters that differ from the defaults: a sweep's task keys stay those of
    the same sweep that names only them, so their stored runs are found again."""
    defaults = {p.name: p.default for p in bound.spec.parameters}
    return {k: v for k, v in bound.params.items() if v != defaults.get(k)}


def as_bound(value: str | System | BoundSystem) -> BoundSystem:
    """What the runners accept: a bound system, a System, or an installed name."""
    return value if isinstance(value, BoundSystem) else system(value)
