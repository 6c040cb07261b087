"""Exceptions raised by pfollow.

Every error raised on purpose by the library derives from :class:`PfollowError`, so
callers can catch one type. Messages name the offending key, file or value and,
where there is a finite set of valid choices, list them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping


def _choices(choices: Iterable[str]) -> str:
    return ", ".join(repr(c) for c in choices)


def literal(text: object) -> str:
    """``text`` as it is inside a message with mentions (its braces doubled, so that
    :meth:`PfollowError.render` leaves them as they are)."""
    return str(text).replace("{", "{{").replace("}", "}}")


class PfollowError(Exception):
    """Base class of all errors raised by pfollow.

    A message may point to other parameters, written ``{name}`` in the message with ``name``
    in ``mentions`` (``"lock the others ({locked_joints})"``): ``str()`` names each as the
    library does (``locked_joints``), and :meth:`render` as a caller's keys do (the
    configuration layer's ``robot.locked_joints``), without reading the text.
    """

    def __init__(self, *args, mentions: Iterable[str] = ()):
        self.mentions: tuple[str, ...] = tuple(mentions)
        self.template = str(args[0]) if args else ""
        if self.mentions:
            args = (self.render({}), *args[1:])
        super().__init__(*args)

    def render(self, keys: Mapping[str, str]) -> str:
        """The message with each mentioned parameter named ``keys[name]`` (its own name
        where ``keys`` has none)."""
        if not self.mentions:
            return str(self)
        return self._named(self.template, keys)

    def _named(self, template: str, keys: Mapping[str, str]) -> str:
        """``template`` with each mention named ``keys[name]``, or its own name."""
        return template.format_map({n: keys.get(n, n) for n in self.mentions})


class MissingExtra(PfollowError, ImportError):
    """A feature needs packages of an optional extra that is not installed (for example
    sweeps and tuning: ``pip install "pfollow[study]"``)."""

    def __init__(self, feature: str, extra: str, missing: Iterable[str]):
        self.feature = feature
        self.extra = extra
        self.missing = list(missing)
        super().__init__(
            f"{feature} needs the {extra!r} extra (missing: {', '.join(self.missing)}): "
            f'pip install "pfollow[{extra}]"'
        )


class ModelError(PfollowError, ValueError):
    """A robot model cannot be loaded or is not physically valid."""


class RobotNotFound(ModelError):
    """A URDF file or an example-robot-data name does not exist."""

    def __init__(self, name: str, choices: Iterable[str] = ()):
        choices = list(choices)
        msg = f"robot {name!r} not found: it is neither a URDF file nor an example-robot-data name"
        if choices:
            msg += f" (example robots: {_choices(choices)})"
        super().__init__(msg)
        self.name = name
        self.choices = choices


class FrameNotFound(ModelError):
    """The requested end-effector frame is not in the model."""

    def __init__(self, frame: str, choices: Iterable[str]):
        self.frame = frame
        self.choices = list(choices)
        super().__init__(
            f"frame {frame!r} not found in the model; frames: {_choices(self.choices)}"
        )


class InvalidInertia(ModelError):
    """A body's inertial parameters are not physically valid."""


class UnsupportedRobot(ModelError):
    """The model is valid but not one pfollow can control (joint kind, number of joints)."""


class InvalidParameter(PfollowError, ValueError):
    """A gain, curve or timing parameter has a value outside its allowed range.

    ``names`` are the parameters the error is about, as the raising function or class names
    them (``Helix(radius=-1)``: ``("radius",)``; empty when it is about no one parameter);
    the message reads ``"radius: -1 must be > 0"``. The configuration layer maps the names
    to its keys (``path.radius``) without reading the message.
    """

    def __init__(
        self,
        message: str,
        name: str | tuple[str, ...] | None = None,
        mentions: Iterable[str] = (),
    ):
        self.names: tuple[str, ...] = (name,) if isinstance(name, str) else tuple(name or ())
        self.message = message
        prefix = ", ".join(self.names)
        if mentions:  # a template: the prefix kept literal, the message rendered
            prefix = literal(prefix)
        super().__init__(f"{prefix}: {message}" if self.names else message, mentions=mentions)

    def renamed(self, names: Iterable[str], keys: Mapping[str, str] | None = None) -> str:
        """The message with ``names`` (one per :attr:`names`) in place of the parameters, and
        the mentioned ones named by ``keys`` (:meth:`PfollowError.render`)."""
        message = self._named(self.message, keys or {}) if self.mentions else self.message
        return f"{', '.join(names)}: {message}"


class ParameterNotFound(InvalidParameter):
    """An unknown dynamic parameter name was requested."""

    def __init__(self, name: str, choices: Iterable[str]):
        self.choices = list(choices)
        super().__init__(
            f"unknown dynamic parameter {name!r}; valid names: {_choices(self.choices)}"
        )
        self.name = name


class ProjectionError(PfollowError):
    """The orthogonal projection of the tool onto the path could not be found."""


class SimulationError(PfollowError):
    """A simulation step failed. ``time`` is the simulated time [s] at which it failed,
    ``cause`` what happened, ``explanation`` why (the likely cause), if known."""

    def __init__(self, time: float, cause: str, explanation: str = ""):
        self.time = float(time)
        self.cause = cause
        self.explanation = explanation
        why = f"; {explanation}" if explanation else ""
        super().__init__(f"at t = {self.time:.6g} s: {cause}{why}")

    def explained(self, explanation: str) -> SimulationError:
        """The same error (same type, time and cause) with another explanation."""
        error = type(self).__new__(type(self))
        error.__dict__.update(self.__dict__)
        SimulationError.__init__(error, self.time, self.cause, explanation)
        error.__cause__ = self.__cause__
        return error


def as_simulation_error(exc: Exception, t: float) -> SimulationError:
    """The error a simulation reports for ``exc`` raised at time t [s]: ``exc`` itself if it
    is a :class:`SimulationError`, else one that names it (``exc`` as its cause)."""
    if isinstance(exc, SimulationError):
        return exc
    err = SimulationError(t, f"{type(exc).__name__}: {exc}")
    err.__cause__ = exc
    return err


class Diverged(SimulationError):
    """The state grows without bound: a joint speed beyond
    :data:`pfollow.engines.stability.MAX_JOINT_SPEED`, or not finite. The message gives the
    likely cause (the damping gain against its stability bound, else Gamma, Kp or dt)."""


class NonFiniteState(Diverged):
    """The simulated state or the control became NaN or infinite (the run diverged)."""


class SingularConfiguration(SimulationError):
    """The map P J from joint velocities to path-coordinate rates is not invertible."""


class NoSymbolicForm(PfollowError):
    """A stage has no symbolic (CasADi) form, so the compiled engine cannot run it."""

    def __init__(self, stage: object, what: str = ""):
        self.stage = type(stage).__name__
        detail = f" ({what})" if what else ""
        super().__init__(
            f"{literal(self.stage)} has no symbolic form{literal(detail)}; the compiled engine "
            "cannot run it: use {engine}: pinocchio or auto",
            mentions=("engine",),
        )


class EngineError(PfollowError):
    """The compiled engine cannot be built here: no C compiler where one is required, or
    the compiler failed on the generated code. (A symbolic model that disagrees with
    Pinocchio is a :class:`ModelError`.)"""


class PfollowWarning(UserWarning):
    """Base class of the warnings pfollow issues (the command line prints each as one line)."""


class MeshNotFound(PfollowWarning):
    """A URDF names a mesh file that does not resolve: simulation is unaffected, the viewer
    draws that link without it."""
