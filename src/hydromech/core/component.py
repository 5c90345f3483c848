"""Component: the base of every model part (the partial models of [@MSL], MTK's components).

A component declares parameters as class attributes (:class:`Param`), build-time options
beside them (:class:`Option`: start values, choices of equations, data), its connectors and
internal variables in :meth:`setup`, and its physics in :meth:`equations` as sympy expressions.
A bare expression ``e`` in the list means ``e = 0``.
"""
from __future__ import annotations

import contextvars
import fnmatch
import inspect
import math
import re
import types
import warnings

import sympy as sp

from .connectors import Connector, RealInput, RealOutput, check_connectable
from .errors import ModelError
from .variables import REQUIRED, Option, Param, ParamInfo, VarInfo, der, time

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: the full name of the composite whose setup() is running, plus "." ("" outside any): a
#: component built inside it is named <prefix><name> from birth, since its symbols are named
#: when it is built and renaming them afterwards would mean rewriting every expression it holds
_PREFIX = contextvars.ContextVar("hydromech_component_prefix", default="")
#: the composites whose setup() is running, outermost first: a sub-component's parameter
#: may be bound to a parameter of any of them (see Component, Hierarchy)
_ENCLOSING = contextvars.ContextVar("hydromech_enclosing_composites", default=())
#: the fluid a System gives a composite's hydraulic sub-components while it rebuilds the
#: composite (System.add with a fluid): taken by every component built with fluid=None
_FLUID = contextvars.ContextVar("hydromech_default_fluid", default=None)


def _valid_name(name) -> bool:
    """An identifier, or the dotted full name of a sub-component (identifiers at each level)."""
    return isinstance(name, str) and all(_NAME.match(part) for part in name.split("."))


class Component:
    """Base class.  ``Component(name, **parameter_and_option_values)``.

    Subclasses: declare ``Param`` class attributes (FMU parameters) and ``Option`` class
    attributes (build-time options: start values, choices of equations, data tables), override
    :meth:`setup` to create connectors (:meth:`add_port`, :meth:`input`, :meth:`output`) and
    variables (:meth:`variable`), and :meth:`equations` to return the component's equations.
    :meth:`configure` derives build-time data from the options when a class needs that,
    :meth:`check_parameters` checks parameter values against each other.

    ``positional_args``: the names (options or parameters) the constructor also takes
    positionally after the name, in order (``TablePlayback("tab", times, values)``).

    Hierarchy: in :meth:`setup` a component may build sub-components and :meth:`add` them,
    :meth:`connect` their ports (and its own), and :meth:`expose` an inner port as its own.
    A component built inside another's setup() is named under it from birth: its ``name`` is
    the full name ("cyl.chamber"), ``local_name`` the identifier it was given ("chamber"),
    and its symbols are named after the full name ("cyl.chamber.p").  System.add flattens
    such a composite into its components and connections (see System.add).  Values go down
    in two ways.  As numbers: an Option of the composite (or a literal) passed to the
    sub-component's constructor; the sub-component's parameter is then the FMU parameter
    (``cyl.chamber.V``).  Or bound, as a Modelica modifier ``Volume chamber(V = V_0)``: one
    of the enclosing composite's own Param symbols passed as the value
    (``Volume("chamber", V=self.V_0)``).  The sub-component's equations then use the
    composite's symbol and it gets no FMU parameter of its own for it: the FMU, start values,
    the diagnosis' candidates and studies see only ``cyl.V_0``.  Its declaration (unit, min,
    max) is kept in ``bindings`` (a ParamInfo whose ``bound_to`` is the composite's): the
    units must agree, and the composite's value is checked against the declared range when
    the sub-component is built and again when a System is flattened (the error names both).
    Only a parameter itself can be bound (of the composite whose setup() runs, or of one
    enclosing it), not an expression of parameters; nor a parameter declared
    ``tunable=False`` (its value is used when the component is built).
    """

    # the hierarchy's defaults, read-only, for a component unpickled from before it existed
    # (__init__ gives every new component its own)
    _prefix = ""
    _parent = None
    _system = None
    #: True for a composite a System extends (System.extend): its sub-components are named
    #: as the System's own ("valve", not "actuator.valve"), as a Modelica ``extends`` clause does
    _extends = False
    children = types.MappingProxyType({})
    exposed = types.MappingProxyType({})
    inner_connections = ()

    #: option or parameter names the constructor accepts positionally after ``name``
    positional_args: tuple[str, ...] = ()
    #: deprecated keyword spellings {old: new}: the old one still works, with a
    #: DeprecationWarning (``Orifice("o", Cd=0.6)`` means ``C_d=0.6``)
    param_aliases: dict[str, str] = {}
    #: parameters/options whose defaults come from the ``fluid`` option (a
    #: hydromech.components.fluid.Fluid): {parameter or option name: Fluid field}
    fluid_fields: dict[str, str] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        params, options = cls.param_declarations(), cls.option_declarations()
        both = set(params) & set(options)
        if both:
            raise ModelError(f"{cls.__name__}: {', '.join(sorted(both))} declared both as "
                             "Param and as Option")
        for k in cls.positional_args:
            if k not in params and k not in options:
                raise ModelError(f"{cls.__name__}: positional_args names {k!r}, which is "
                                 "neither a parameter nor an option")
        # help() and inspect.signature show the options; a class with its own __init__ keeps
        # the signature it states
        cls.__signature__ = cls._signature() if cls.__init__ is Component.__init__ else None

    def __new__(cls, *args, **kwargs):
        self = super().__new__(cls)
        # what the constructor was given (a subclass' own __init__ included), so that
        # System.add can build a composite again with a System's fluid (see _rebuild)
        self._init_args = (args, dict(kwargs))
        return self

    def __init__(self, name: str, *args, **kwargs):
        cls = type(self)
        if not _valid_name(name):
            raise ModelError(f"component name {name!r} must be an identifier (letters, digits, _)")
        self._given_name = name
        # a rebuild in place (use_fluid, _rebuild) keeps the place in the hierarchy the
        # component had; a new one takes it from the composite whose setup() builds it
        if "_prefix" not in self.__dict__:
            self._prefix = _PREFIX.get()
        self.__dict__.setdefault("_parent", None)       # the composite it was added to
        self.__dict__.setdefault("_system", None)       # name of the System it is in
        #: the full name: "cyl.chamber_A" for sub-component chamber_A of composite cyl (its
        #: symbols are named after it); local_name is the last part, "chamber_A"
        self.name = self._prefix + name
        self.local_name = self.name.rpartition(".")[2]
        self.ports: dict[str, Connector] = {}
        #: sub-components {local name: component} (a composite's; see add)
        self.children: dict[str, Component] = {}
        #: inner ports shown as this component's own {port name: inner connector} (expose)
        self.exposed: dict[str, Connector] = {}
        #: connections between the ports of the sub-components and its own (connect)
        self.inner_connections: list[tuple[Connector, Connector]] = []
        self.vars: dict[str, VarInfo] = {}
        #: its own parameters {name: ParamInfo}: the FMU parameters it adds to a model
        self.params: dict[str, ParamInfo] = {}
        #: its parameters bound to a parameter of an enclosing composite {name: ParamInfo
        #: with bound_to}; not FMU parameters (see the class docstring, Hierarchy)
        self.bindings: dict[str, ParamInfo] = {}
        pos = cls.positional_args
        if len(args) > len(pos):
            raise ModelError(f"{cls.__name__} '{self.name}': takes {len(pos)} positional "
                             f"argument(s) after the name ({', '.join(pos) or 'none'}), "
                             f"got {len(args)}; give parameters and options as keywords")
        for key, value in zip(pos, args):
            if key in kwargs:
                raise ModelError(f"{cls.__name__} '{self.name}': {key} given both positionally "
                                 "and as a keyword")
            kwargs[key] = value
        for old, new in cls.param_aliases.items():
            if old in kwargs:
                warnings.warn(f"{cls.__name__} '{self.name}': the keyword {old} is deprecated; "
                              f"write {new}", DeprecationWarning, stacklevel=2)
                if new in kwargs:
                    raise ModelError(f"{cls.__name__} '{self.name}': {old} and {new} are the same "
                                     f"parameter; give {new} only")
                kwargs[new] = kwargs.pop(old)
        declared, options = self.param_declarations(), self.option_declarations()
        given_options = [k for k in options if k in kwargs]
        if cls.fluid_fields and "fluid" in options and kwargs.get("fluid") is None \
                and _FLUID.get() is not None:
            kwargs["fluid"] = _FLUID.get()
        if cls.fluid_fields and "fluid" in options:
            # the keywords as given, so that a System's fluid can rebuild the component
            self._given = dict(kwargs)
            fluid = options["fluid"].convert(kwargs.get("fluid"),
                                             f"{cls.__name__} '{self.name}': option fluid")
            if fluid is not None:       # the fluid sets defaults; explicit keywords win
                for key, fname in cls.fluid_fields.items():
                    kwargs.setdefault(key, getattr(fluid, fname))
        for oname, decl in options.items():
            if oname in kwargs:
                value = decl.convert(kwargs.pop(oname),
                                     f"{cls.__name__} '{self.name}': option {oname}")
            elif decl.required:
                raise ModelError(f"{cls.__name__} '{self.name}': option {oname} "
                                 f"({decl.description or 'no default'}) must be given")
            else:
                value = decl.default
            setattr(self, oname, value)
        self.configure(kwargs)
        unknown = set(kwargs) - set(declared)
        if unknown:
            raise ModelError(f"{cls.__name__} '{self.name}': unknown parameter(s)/option(s) "
                             f"{', '.join(sorted(unknown))}; its parameters are "
                             f"{', '.join(declared) or 'none'}; its options are "
                             f"{', '.join(options) or 'none'}")
        for pname, decl in declared.items():
            info = ParamInfo(sp.Symbol(f"{self.name}.{pname}", real=True), decl.default, decl.unit,
                             decl.description, decl.min, decl.max, decl.min_inclusive,
                             decl.max_inclusive, owner=self.name, fit=decl.fit,
                             tunable=decl.tunable)
            value = kwargs.get(pname, decl.default)
            if isinstance(value, sp.Basic) and not value.is_number:
                info.bound_to = self._binding_target(pname, decl, value)
                info.check_bound()
                info.value = info.bound_to.value
                self.bindings[pname] = info
                setattr(self, pname, info.bound_to.symbol)
                continue
            info.check(value)
            info.value = float(value)
            self.params[pname] = info
            setattr(self, pname, info.symbol)
        # components built inside setup() are this one's sub-components: named under it
        token = _PREFIX.set(self._prefix if self._extends else self.name + ".")
        outer = _ENCLOSING.set(_ENCLOSING.get() + (self,))
        try:
            self.setup()
        finally:
            _ENCLOSING.reset(outer)
            _PREFIX.reset(token)
        self._mark_given_starts(options, given_options)
        try:
            self.check_parameters()
        except KeyError as exc:     # it reads self.params[k] of a bound k: say so
            if exc.args and exc.args[0] in self.bindings:
                k = exc.args[0]
                raise ModelError(f"{cls.__name__} '{self.name}': parameter {k} is bound to "
                                 f"{self.bindings[k].bound_to.name}, but its "
                                 "check_parameters() reads its value when it is built; pass "
                                 f"{k} a number") from None
            raise

    def _binding_target(self, pname: str, decl: Param, value) -> ParamInfo:
        """The ParamInfo of the enclosing composite's parameter whose symbol ``value`` is
        (the composite whose setup() runs, or one enclosing it); ModelError, naming this
        component, the parameter and what it may take, for anything else."""
        where = f"{type(self).__name__} '{self.name}': parameter {pname} = {value}"
        enclosing = _ENCLOSING.get()
        own = [(c, info) for c in reversed(enclosing) for info in c.params.values()]
        allowed = "; ".join(f"{c.name}: {', '.join(c.params) or 'none'}"
                            for c in reversed(enclosing))
        what = (f"a number, or one parameter of an enclosing composite, bound as it is "
                f"(self.<name> in its setup(); {allowed})" if enclosing else
                "a number (it is built outside any composite's setup(), so there is no "
                "composite parameter to bind it to)")
        if not isinstance(value, sp.Symbol):
            raise ModelError(f"{where}: a parameter takes {what}; an expression of "
                             "parameters cannot be bound: declare a parameter of the "
                             "composite for the value itself, or pass a number")
        target = next((info for c, info in own if info.symbol == value), None)
        if target is None:
            raise ModelError(f"{where}: {value} is not a parameter of an enclosing "
                             f"composite; a parameter takes {what}")
        if not decl.tunable:
            raise ModelError(f"{where}: {pname} is declared tunable=False (its value is "
                             "used when the component is built), so it cannot be bound; "
                             "pass it a number")
        from ..fmu_export.units import same_dimension, si_factor
        try:
            mine, theirs = si_factor(decl.unit, pname), si_factor(target.unit, target.name)
            agree = same_dimension(mine, theirs) and math.isclose(mine.factor, theirs.factor)
        except ValueError:
            agree = decl.unit == target.unit
        if not agree:
            raise ModelError(f"{where}: {pname} is in [{decl.unit or '1'}], {target.name} "
                             f"in [{target.unit or '1'}]; a bound parameter must have the "
                             "unit of the one it is bound to")
        return target

    def _mark_given_starts(self, options, given_options) -> None:
        """Mark the start values that options given by keyword set (Option.start_of)."""
        for oname in given_options:
            for pattern in options[oname].start_of:
                hits = fnmatch.filter(self.vars, pattern)
                if not hits:
                    raise ModelError(f"{type(self).__name__} '{self.name}': option {oname} "
                                     f"declares start_of={pattern!r}, which names no "
                                     f"variable (it has {', '.join(self.vars) or 'none'})")
                for v in hits:
                    self.vars[v].start_given = True

    # ---- declarations -------------------------------------------------------------------
    @classmethod
    def param_declarations(cls) -> dict[str, Param]:
        """All Param declarations of this class and its bases, in declaration order."""
        out: dict[str, Param] = {}
        for klass in reversed(cls.__mro__):
            for key, val in vars(klass).items():
                if isinstance(val, Param):
                    out[key] = val
        return out

    @classmethod
    def option_declarations(cls) -> dict[str, Option]:
        """All Option declarations of this class and its bases, in declaration order.  A
        subclass overrides an inherited option by declaring it again, and removes it by
        assigning the name anything else (``M = None``: the class derives it itself)."""
        out: dict[str, Option] = {}
        for klass in reversed(cls.__mro__):
            for key, val in vars(klass).items():
                if isinstance(val, Option):
                    out[key] = val
                elif key in out:
                    del out[key]
        return out

    @classmethod
    def options(cls) -> dict[str, Option]:
        """The options table of this class: {name: Option} in declaration order (each with
        default, unit, description and :meth:`Option.allowed`)."""
        return cls.option_declarations()

    @classmethod
    def options_table(cls) -> str:
        """The options as a plain-text table (name, default, unit, allowed values,
        description), one line per option."""
        rows = [("name", "default", "unit", "allowed", "description")]
        rows += [(k, repr(o.default), o.unit or "-", o.allowed(), o.description)
                 for k, o in cls.options().items()]
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        return "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:4], widths)) + "  " + r[4]
                         for r in rows)

    def option_values(self) -> dict:
        """{name: value} of this instance's options (what the constructor was given, as
        stored), so ``type(c)(c.name, **c.option_values(), **parameter values)`` builds it
        again."""
        return {k: getattr(self, k) for k in self.option_declarations()}

    @classmethod
    def _signature(cls):
        P = inspect.Parameter
        options = cls.option_declarations()
        ps = [P("name", P.POSITIONAL_OR_KEYWORD, annotation=str)]
        params = cls.param_declarations()
        for k in cls.positional_args:
            d = options[k].default if k in options else params[k].default
            ps.append(P(k, P.POSITIONAL_OR_KEYWORD,
                        default=P.empty if d is REQUIRED else d))
        ps += [P(k, P.KEYWORD_ONLY, default=P.empty if o.required else o.default)
               for k, o in options.items() if k not in cls.positional_args]
        ps.append(P("parameters", P.VAR_KEYWORD))
        try:
            return inspect.Signature(ps)
        except ValueError:      # a required positional after one with a default
            return None

    def configure(self, params: dict) -> None:
        """Derive build-time data from the options.  Called once the options are set (as
        attributes) and before the parameters are; ``params`` holds the parameter keywords
        given, which an override may read or edit (a datasheet converted to parameters).
        Override in subclasses; the default does nothing."""

    def use_fluid(self, fluid) -> bool:
        """Give this component the fluid ``fluid`` (a System's medium) unless it was built
        with a ``fluid`` of its own or takes none: it is built again in place with the same
        keywords and ``fluid=fluid``, so explicit keyword values still win.  Returns whether
        it changed.  Call it before the component is connected (System.add does); start
        values changed with set_start before are rebuilt from the options."""
        if not self.fluid_fields or "fluid" not in self.option_declarations() \
                or getattr(self, "fluid", None) is not None:
            return False
        self.__init__(self._given_name, **{**self._given, "fluid": fluid})
        return True

    def check_parameters(self) -> None:
        """Checks of the parameter values against each other (``lower < upper``), run once
        the component is built; raise ModelError naming the component.  Such parameters are
        declared ``tunable=False``, since the FMU cannot repeat the check.  Override in
        subclasses; the default does nothing."""

    def setup(self) -> None:
        """Create connectors and variables.  Override in subclasses."""

    def equations(self) -> list:
        """The component's equations (sympy Eq or expressions meaning expr = 0)."""
        return []

    def add_port(self, cls, name: str, **kwargs) -> Connector:
        """Declare a connector of class ``cls`` called ``name`` and return it."""
        if name in self.ports:
            raise ModelError(f"component '{self.name}': port {name} declared twice")
        c = cls(self, name, **kwargs)
        self.ports[name] = c
        return c

    def input(self, name, unit="", description="", nominal=1.0) -> RealInput:
        """Declare a causal real input [unit]."""
        return self.add_port(RealInput, name, unit=unit, description=description, nominal=nominal)

    def output(self, name, unit="", description="", nominal=1.0) -> RealOutput:
        """Declare a causal real output [unit]."""
        return self.add_port(RealOutput, name, unit=unit, description=description, nominal=nominal)

    # ---- hierarchy: sub-components, inner connections, exposed ports ----------------------
    def add(self, component: "Component") -> "Component":
        """Make ``component`` a sub-component of this one and return it; call it in
        :meth:`setup`, on a component built there (``self.add(Volume("chamber", V=1e-4))``),
        so that it is named under this one from birth: ``<self.name>.chamber``, its variables
        ``<self.name>.chamber.p``.  When a System adds this component it adds the whole tree
        (see System.add); the compiler sees the sub-components as ordinary components."""
        where = f"{type(self).__name__} '{self.name}'"
        if not isinstance(component, Component):
            raise ModelError(f"{where}: add() takes a Component, got {component!r}")
        if self._system is not None or self._parent is not None:
            raise ModelError(f"{where}: cannot add '{component.name}': '{self.name}' is "
                             "already part of a system or composite; add sub-components in "
                             "setup()")
        if component._parent is not None:
            raise ModelError(f"{where}: '{component.name}' is already a sub-component of "
                             f"'{component._parent.name}'")
        if component._system is not None:
            raise ModelError(f"{where}: '{component.name}' is already in system "
                             f"'{component._system}'")
        local = component.local_name
        if local in self.children:
            raise ModelError(f"{where}: a sub-component named '{local}' exists already "
                             f"(its sub-components are {', '.join(self.children)})")
        if local in self.ports or local in self.exposed:
            raise ModelError(f"{where}: '{local}' is the name of one of its ports; a "
                             "sub-component needs another name")
        full = self._prefix + local if self._extends else f"{self.name}.{local}"
        if component.name != full:
            raise ModelError(f"{where}: '{component.name}' was built outside its setup(); "
                             f"build sub-components inside setup(), so that their variables "
                             f"are named '{full}.*'")
        component._parent = self
        self.children[local] = component
        return component

    def connect(self, a, b, *more) -> None:
        """Connect ports of this component's sub-components (their exposed ones included)
        and its own, as System.connect does: ``a`` to ``b`` and to any further ones.  Give
        connectors or their names relative to this component ("chamber.port", or "u" for
        its own port u)."""
        first = self._inner(a)
        for other in (b,) + more:
            other = self._inner(other)
            check_connectable(f"{type(self).__name__} '{self.name}'", first, other)
            self.inner_connections.append((first, other))

    def expose(self, name: str, connector) -> Connector:
        """Show the port ``connector`` of a sub-component (or a name "chamber.port") as this
        component's port ``name`` and return it: a System (or an enclosing composite)
        connects to it as the attribute ``cyl.name`` or by the name "cyl.name".  The attribute
        is looked up in ``exposed`` each time (do not assign it), so it follows when
        System.replace swaps the sub-component.  It stays the sub-component's connector (its
        variables keep their names, ``cyl.chamber.port.p``); only the way to reach it is
        new, so no equation is added."""
        where = f"{type(self).__name__} '{self.name}'"
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelError(f"{where}: port name {name!r} must be an identifier")
        if name in self.ports or name in self.exposed:
            raise ModelError(f"{where}: port {name} declared twice")
        if name in self.children:
            raise ModelError(f"{where}: '{name}' is the name of a sub-component; an exposed "
                             "port needs another name")
        if hasattr(type(self), name) or name in self.__dict__:
            raise ModelError(f"{where}: cannot expose a port as {name}: that is an attribute "
                             f"of the {type(self).__name__} already")
        c = self._inner(connector)
        if c.owner is self:
            raise ModelError(f"{where}: {c.full_name} is its own port already")
        self.exposed[name] = c
        return c

    def get_port(self, name: str) -> Connector:
        """The port ``name``: one declared by :meth:`add_port` or one exposed."""
        if name in self.ports:
            return self.ports[name]
        if name in self.exposed:
            return self.exposed[name]
        raise ModelError(f"component '{self.name}' has no port {name}; its ports are "
                         f"{', '.join([*self.ports, *self.exposed]) or 'none'}")

    def __getattr__(self, name):
        # only called when ordinary lookup fails: an exposed port by its name (cyl.port)
        exposed = self.__dict__.get("exposed")
        if exposed is not None and name in exposed:
            return exposed[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def walk(self):
        """This component and every sub-component below it, parents before children, in
        the order they were added."""
        yield self
        for child in self.children.values():
            yield from child.walk()

    def _inner(self, ref) -> Connector:
        """The connector ``ref`` names, which must be this component's own port or one of
        a direct sub-component's (declared or exposed)."""
        where = f"{type(self).__name__} '{self.name}'"
        if isinstance(ref, str):
            head, _, port = ref.rpartition(".")
            owner = self if not head else self.children.get(head)
            if owner is None:
                raise ModelError(f"{where}: unknown connection target '{ref}': no "
                                 f"sub-component '{head}' (it has "
                                 f"{', '.join(self.children) or 'none'})")
            return owner.get_port(port)
        if isinstance(ref, Connector):
            reachable = [*self.ports.values(), *self.exposed.values()]
            for child in self.children.values():
                reachable += [*child.ports.values(), *child.exposed.values()]
            if any(ref is c for c in reachable):
                return ref
            raise ModelError(f"{where}: cannot connect {ref.full_name}: it is not a port of "
                             f"'{self.name}' or of one of its sub-components "
                             f"({', '.join(self.children) or 'none'}); add the component "
                             "first, or expose the port of a deeper one")
        raise ModelError(f"{where}: unknown connection target {ref!r}; give a connector or "
                         "its name 'subcomponent.port'")

    def _rebuild(self, fluid) -> None:
        """Build this composite again in place, as constructed, with every hydraulic
        sub-component that was given no fluid taking ``fluid`` (a System's; see System.add).
        Connectors are new objects afterwards; names and symbols are the same."""
        args, kwargs = self._init_args
        token = _FLUID.set(fluid)
        try:
            self.__init__(*args, **kwargs)
        finally:
            _FLUID.reset(token)

    def variable(self, name, unit="", description="", start=0.0, nominal=1.0,
                 state_select="default", min=None, max=None) -> sp.Symbol:
        """Declare an internal time-varying variable and return its symbol ``<comp>.<name>``."""
        if name in self.vars:
            raise ModelError(f"component '{self.name}': variable {name} declared twice")
        sym = sp.Symbol(f"{self.name}.{name}", real=True)
        self.vars[name] = VarInfo(sym, unit, description, float(start), float(nominal),
                                  min, max, state_select, owner=self.name)
        return sym

    def set_start(self, name: str, value: float) -> None:
        """Set the start value of internal variable ``name`` (in its unit); a start value set
        here counts as given, so it survives alias elimination (see VarInfo.start_given)."""
        if name not in self.vars:
            raise ModelError(f"component '{self.name}' has no variable {name}")
        self.vars[name].start = float(value)
        self.vars[name].start_given = True

    # ---- helpers usable inside equations ------------------------------------------------
    der = staticmethod(der)
    time = time

    def all_vars(self) -> list[VarInfo]:
        """Internal and connector variables of this component (its sub-components' are
        theirs, exposed ports included)."""
        out = list(self.vars.values())
        for p in self.ports.values():
            out.extend(p.vars.values())
        return out

    def __repr__(self):
        return f"<{type(self).__name__} '{self.name}'>"
