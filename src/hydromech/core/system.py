"""System: a set of components and the connections between their connectors."""
from __future__ import annotations

import re

import sympy as sp

from .component import Component
from .connectors import Connector, RealInput, RealOutput, check_connectable
from .errors import ModelError
from .variables import VarInfo

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class _Interface:
    """Owner of the top-level input connectors (so they look like any other connector)."""
    name = ""

    def __repr__(self):
        return "<system interface>"


class System:
    """A model: components, connections, top-level inputs and outputs.

    >>> sys = System("msd")
    >>> m = sys.add(Mass("m", m=2.0))
    >>> sys.connect(m.flange, k.flange_a)

    fluid: the circuit's medium (a hydromech.components.fluid.Fluid, default None).  Every
    hydraulic component added afterwards that was not given a ``fluid`` of its own takes it:
    its rho, E, nu (and the air of Volumes and cylinders) default to the fluid's, while
    values given to the component as keywords still win.
    """

    def __init__(self, name: str, description: str = "", fluid=None):
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelError(f"system name {name!r} must be an identifier (letters, digits, _)")
        self.name = name
        self.description = description
        self.components: dict[str, Component] = {}
        self.connections: list[tuple[Connector, Connector]] = []
        self.inputs: dict[str, RealOutput] = {}    # top-level inputs drive component inputs
        self.outputs: dict[str, tuple[VarInfo, sp.Expr]] = {}
        self._iface = _Interface()
        if fluid is not None:
            from ..components.fluid import Fluid
            if not isinstance(fluid, Fluid):
                raise ModelError(f"system '{name}': fluid = {fluid!r} must be a "
                                 "hydromech.components.fluid.Fluid")
        self.fluid = fluid

    # ---- building -------------------------------------------------------------------------
    def add(self, component: Component) -> Component:
        """Add a component and return it.  Names must be unique within the system.

        A composite (a component with sub-components, see Component.add) is flattened here:
        it and every component below it go into ``components`` under their full names
        ("cyl", "cyl.chamber", ...), parents first, and its inner connections into
        ``connections``, so the compiler, the FMU export and the diagnosis see ordinary
        components and connections.  With a system ``fluid``, a composite holding hydraulic
        components without a fluid of their own is built again first, each of them taking
        it (start values set with set_start before are then rebuilt from the options)."""
        if not isinstance(component, Component):
            raise ModelError(f"system '{self.name}': add() takes a Component, got {component!r}")
        parent = getattr(component, "_parent", None)
        if parent is not None:
            raise ModelError(f"system '{self.name}': '{component.name}' is a sub-component of "
                             f"'{parent.name}'; add '{parent.name}' instead")
        if component.children and component._system is not None:
            raise ModelError(f"system '{self.name}': composite '{component.name}' is already "
                             f"in system '{component._system}'; build another one")
        head = component.name.rpartition(".")[0]
        if head and head not in self.components:
            raise ModelError(f"system '{self.name}': '{component.name}' is a full name under "
                             f"'{head}', which is not a component of this system")
        if component.name in self.components or component.name in self.inputs \
                or component.name in self.outputs:
            raise ModelError(f"system '{self.name}': a component or variable named "
                             f"'{component.name}' already exists")
        self._take_fluid(component)
        tree = list(component.walk())
        for c in tree[1:]:
            if c.name in self.components:
                raise ModelError(f"system '{self.name}': a component named '{c.name}' "
                                 f"already exists (a sub-component of '{component.name}')")
        for c in tree:
            self.components[c.name] = c
        if component.children:
            for c in tree:
                c._system = self.name
                self.connections.extend(c.inner_connections)
        return component

    def _take_fluid(self, component: Component) -> None:
        """Give the system's ``fluid`` (if any) to ``component``'s hydraulic parts that have
        none: a plain component takes it directly, a composite is built again with it."""
        fluid = getattr(self, "fluid", None)
        if fluid is None:
            return
        if not component.children:
            component.use_fluid(fluid)
        elif any(c.fluid_fields and getattr(c, "fluid", 0) is None for c in component.walk()):
            component._rebuild(fluid)

    def extend(self, component: Component) -> Component:
        """Add composite ``component`` as a Modelica ``extends`` clause takes in a base class: its
        sub-components become components of this system under their own names (``valve``,
        ``valve.K_v``; :meth:`add` names them ``actuator.valve``, ``actuator.valve.K_v``),
        and its exposed ports are reached through it as after :meth:`add`
        (``actuator.port_P``).  A builder that wired the parts by hand keeps every name
        (FMU variables, start values, diagnosis candidates) when it switches to the
        composite.  The composite is built again in place for it; it must not be in a
        system or composite yet.  Returns it."""
        if not isinstance(component, Component) or not component.children:
            raise ModelError(f"system '{self.name}': extend() takes a composite (a component "
                             f"with sub-components), got {component!r}; add() a plain one")
        if component._parent is not None or component._system is not None:
            raise ModelError(f"system '{self.name}': cannot extend by '{component.name}': it "
                             "is already part of a system or composite")
        if "." in component.name:
            raise ModelError(f"system '{self.name}': cannot extend by '{component.name}': "
                             "only a top-level composite can be extended")
        component._extends = True
        component._rebuild(getattr(self, "fluid", None))
        return self.add(component)

    def __getitem__(self, name: str) -> Component:
        """The component of full name ``name`` ("cyl" or "cyl.chamber")."""
        try:
            return self.components[name]
        except KeyError:
            raise ModelError(f"system '{self.name}' has no component '{name}'; it has "
                             f"{', '.join(self.components) or 'none'}") from None

    def add_input(self, name: str, unit: str = "", description: str = "", start: float = 0.0,
                  nominal: float = 1.0) -> RealOutput:
        """Declare a top-level input (an FMU input variable) called ``name`` [unit].

        Returns a signal connector that drives the component inputs connected to it."""
        self._check_free_name(name)
        port = RealOutput(self._iface, name, unit=unit, description=description, nominal=nominal)
        sym = sp.Symbol(name, real=True)
        port.v = sym
        port.vars["v"] = VarInfo(sym, unit, description, float(start), float(nominal),
                                 causality="input", owner="")
        self.inputs[name] = port
        return port

    def add_output(self, name: str, expr, unit: str = "", description: str = "",
                   nominal: float = 1.0) -> sp.Symbol:
        """Declare a top-level output (an FMU output variable) ``name`` = ``expr`` [unit].

        ``expr`` is a sympy expression of model variables, or a signal connector."""
        self._check_free_name(name)
        if isinstance(expr, Connector):
            if len(expr.across) != 1 or expr.through:
                raise ModelError(f"system '{self.name}': output {name}: connector "
                                 f"{expr.full_name} has several variables; pass one of them")
            self._check_owned(expr)
            expr = expr.across_symbols()[0]
        expr = sp.sympify(expr)
        sym = sp.Symbol(name, real=True)
        self.outputs[name] = (VarInfo(sym, unit, description, 0.0, float(nominal),
                                      causality="output", owner=""), expr)
        return sym

    def connect(self, a, b, *more) -> None:
        """Connect connectors ``a``, ``b`` (and any further ones, all to ``a``).

        Connectors may be given as objects or as names ``"component.port"``."""
        first = self._resolve(a)
        for other in (b,) + more:
            other = self._resolve(other)
            check_connectable(f"system '{self.name}'", first, other)
            self.connections.append((first, other))

    # ---- editing (used by the diagnosis to add physics to a model) --------------------------
    def copy(self, name: str | None = None) -> "System":
        """An independent deep copy (components included), optionally renamed."""
        import copy as _copy
        out = _copy.deepcopy(self)
        if name is not None:
            out._check_name(name)
            out.name = name
        return out

    def connections_of(self, connector) -> list:
        """Connectors directly connected to ``connector``."""
        c = self._resolve(connector)
        return [b if a is c else a for a, b in self.connections if c in (a, b)]

    def disconnect(self, a, b) -> None:
        """Remove the connection between connectors ``a`` and ``b``."""
        a, b = self._resolve(a), self._resolve(b)
        before = len(self.connections)
        self.connections = [(x, y) for x, y in self.connections
                            if {x, y} != {a, b}]
        if len(self.connections) == before:
            raise ModelError(f"system '{self.name}': {a.full_name} and {b.full_name} are not "
                             "connected")

    def insert(self, component: Component, a, b, port_a: str = "flange_a",
               port_b: str = "flange_b") -> Component:
        """Put ``component`` into the connection a--b: a--component.port_a, component.port_b--b."""
        a, b = self._resolve(a), self._resolve(b)
        self.disconnect(a, b)
        if self.components.get(component.name) is not component:
            self.add(component)
        self.connect(a, component.get_port(port_a))     # a composite's exposed ports too
        self.connect(component.get_port(port_b), b)
        return component

    def remove(self, name: str) -> None:
        """Remove component ``name``; it must no longer be connected or used by an output.
        A composite goes with its sub-components and inner connections; a sub-component
        cannot be removed on its own."""
        comp = self[name]
        if comp._parent is not None:
            raise ModelError(f"system '{self.name}': '{name}' is a sub-component of "
                             f"'{comp._parent.name}'; remove '{comp._parent.name}'")
        tree = list(comp.walk())
        ports = {p for c in tree for p in c.ports.values()}
        # a connection inside the composite goes with it; one to the outside keeps it
        if any((a in ports) != (b in ports) if comp.children else (a in ports or b in ports)
               for a, b in self.connections):
            raise ModelError(f"system '{self.name}': component '{name}' is still connected")
        for c in tree:
            del self.components[c.name]
        if comp.children:
            self.connections = [(a, b) for a, b in self.connections
                                if a not in ports and b not in ports]
            for c in tree:
                c._system = None

    def replace(self, name: str, component: Component) -> Component:
        """Swap component ``name`` for ``component``, which must have ports of the same names
        (e.g. a cylinder for one with entrained air); its connections are kept.

        A top-level composite is swapped for another of the same name (an Actuator for one
        with other friction), the whole tree: the old parts and their inner connections go,
        the new ones come in at the old one's place in the order of components (added or
        extended as the old one was), and every connection from outside reaches the new
        tree by the same name: an exposed or own port by its name, a port of a part
        connected directly by its full name ("cyl.piston.flange").  Nothing changes when a
        port or a variable that an output reads has no counterpart in the new tree: the
        ModelError names it."""
        old = self[name]
        if old.children or component.children:
            return self._replace_tree(old, component)
        parent = old._parent
        if parent is not None and component.name != name:
            raise ModelError(f"system '{self.name}': '{name}' is a sub-component of "
                             f"'{parent.name}': its replacement must have the same name")
        missing = set(old.ports) - set(component.ports)
        if missing:
            raise ModelError(f"system '{self.name}': cannot replace '{name}' by a "
                             f"{type(component).__name__}: it lacks port(s) {', '.join(sorted(missing))}")
        if component.name != name and component.name in self.components:
            raise ModelError(f"system '{self.name}': a component '{component.name}' exists")
        self._take_fluid(component)     # before the swap: taking it rebuilds the ports
        swap = {p: component.ports[k] for k, p in old.ports.items()}
        self.connections = [(swap.get(a, a), swap.get(b, b)) for a, b in self.connections]
        del self.components[name]
        self.components[component.name] = component
        if parent is not None:
            # the composite's view follows: its child, its exposed ports, the ones of the
            # composites above that expose them again, and the inner connections it holds
            component._parent, old._parent = parent, None
            component._system = old._system
            parent.children[old.local_name] = component
            up = parent
            while up is not None:
                up.exposed = {k: swap.get(c, c) for k, c in up.exposed.items()}
                up.inner_connections = [(swap.get(a, a), swap.get(b, b))
                                        for a, b in up.inner_connections]
                up = up._parent
        subs = {}
        for k, p in old.ports.items():
            for x, y in zip(p.across_symbols() + p.through_symbols(),
                            component.ports[k].across_symbols() + component.ports[k].through_symbols()):
                subs[x] = y
        for key, (info, expr) in list(self.outputs.items()):
            self.outputs[key] = (info, expr.xreplace(subs))
        return component

    def _replace_tree(self, old: Component, new: Component) -> Component:
        """System.replace for a composite (see there)."""
        where = f"system '{self.name}': cannot replace '{old.name}'"
        if old._parent is not None:
            raise ModelError(f"{where}: it is a sub-component of '{old._parent.name}'; "
                             "replace a top-level composite")
        if new.name != old.name:
            raise ModelError(f"{where} by '{new.name}': a composite's replacement must "
                             "have the same name (its parts' names follow it)")
        if new._parent is not None or new._system is not None:
            raise ModelError(f"{where}: its replacement is already part of a system or "
                             "composite")
        if old._extends and not new._extends:
            new._extends = True
            new._rebuild(getattr(self, "fluid", None))
        else:
            self._take_fluid(new)
        old_tree, new_tree = list(old.walk()), list(new.walk())
        taken = {c.name for c in old_tree}
        clash = [c.name for c in new_tree if c.name in self.components and c.name not in taken]
        if clash:
            raise ModelError(f"{where}: the replacement's part(s) {', '.join(clash)} clash "
                             "with components of the system")
        inside = {id(p) for c in old_tree for p in c.ports.values()}
        by_name = {f"{c.name}.{k}": p for c in new_tree for k, p in c.ports.items()}
        outward = {id(p): k for k, p in {**old.exposed, **old.ports}.items()}

        def counterpart(p):
            if id(p) in outward:
                k = outward[id(p)]
                try:
                    return new.get_port(k)
                except ModelError:
                    raise ModelError(f"{where}: its replacement has no port {k}, which "
                                     f"{p.full_name} is connected through") from None
            q = by_name.get(f"{p.owner.name}.{p.name}")
            if q is None:
                raise ModelError(f"{where}: {p.full_name}, connected from outside, has no "
                                 "counterpart of that name in the replacement")
            return q

        connections, first_inner = [], None
        for a, b in self.connections:
            ia, ib = id(a) in inside, id(b) in inside
            if ia and ib:           # an inner connection of the old tree: goes
                first_inner = len(connections) if first_inner is None else first_inner
                continue
            connections.append((counterpart(a) if ia else a, counterpart(b) if ib else b))
        known, gone = _symbols(new_tree), _symbols(old_tree)
        for key, (_, expr) in self.outputs.items():
            lost = sorted(str(x) for x in (expr.free_symbols & gone) - known)
            if lost:
                raise ModelError(f"{where}: output {key} reads {', '.join(lost)}, which the "
                                 "replacement does not have")
        # the order of components (and of the states) kept: the new tree where the old was
        items = list(self.components.items())
        at = sum(1 for k, _ in items[:list(self.components).index(old.name)] if k not in taken)
        rest = [(k, c) for k, c in items if k not in taken]
        self.components = dict(rest[:at] + [(c.name, c) for c in new_tree] + rest[at:])
        inner = [pair for c in new_tree for pair in c.inner_connections]
        at = len(connections) if first_inner is None else first_inner
        self.connections = connections[:at] + inner + connections[at:]
        for c in old_tree:
            c._system = None
        for c in new_tree:
            c._system = self.name
        return new

    def drive_input(self, name: str, source) -> None:
        """Replace top-level input ``name`` by the signal output ``source`` (e.g. a recorded
        signal played back), keeping everything the input drove."""
        if name not in self.inputs:
            raise ModelError(f"system '{self.name}' has no input '{name}'; it has "
                             f"{', '.join(self.inputs) or 'none'}")
        port = self.inputs.pop(name)
        src = self._resolve(source)
        self.connections = [(src if a is port else a, src if b is port else b)
                            for a, b in self.connections]
        for key, (info, expr) in list(self.outputs.items()):
            self.outputs[key] = (info, expr.xreplace({port.v: src.v}))

    def _check_name(self, name):
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelError(f"system name {name!r} must be an identifier (letters, digits, _)")

    # ---- pipeline -----------------------------------------------------------------------
    def compile(self, *, progress=False):
        """Run the compiler: returns the flat index-1 model (hydromech.compiler.CompiledModel).
        progress=True shows a bar over the passes (needs tqdm; default off)."""
        from ..compiler import compile_system
        return compile_system(self, progress=progress)

    def export_fmu(self, path=None, *, overwrite: bool = False, **options):
        """Compile to C and write an FMU (Co-Simulation and Model Exchange in one file).

        path: target .fmu file (default ``<name>.fmu`` in the working directory); an existing
        file is only replaced when ``overwrite`` is True.  fmi_version=3 writes FMI 3.0 instead
        of FMI 2.0 (the default, fmi_version=2).  progress=True shows a bar over the stages
        (compiler passes, C code generation, C compiler; needs tqdm; default off).
        Returns the path written."""
        from ..fmu_export.export import export_fmu
        return export_fmu(self, path, overwrite=overwrite, **options)

    # ---- internals ---------------------------------------------------------------------
    def _check_free_name(self, name):
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelError(f"system '{self.name}': name {name!r} must be an identifier")
        if name in self.inputs or name in self.outputs or name in self.components:
            raise ModelError(f"system '{self.name}': the name '{name}' is already used")

    def _check_owned(self, c: Connector):
        owner = c.owner
        if owner is self._iface:
            if self.inputs.get(c.name) is not c:
                raise ModelError(f"system '{self.name}': input {c.name} is not this system's")
            return
        if self.components.get(owner.name) is not owner:
            raise ModelError(f"system '{self.name}': connector {c.full_name} belongs to "
                             f"component '{owner.name}', which was not added to this system")

    def _resolve(self, ref) -> Connector:
        if isinstance(ref, Connector):
            self._check_owned(ref)
            return ref
        if isinstance(ref, str):
            if ref in self.inputs:
                return self.inputs[ref]
            # "comp.port", "cyl.chamber.port" (a sub-component's) or "cyl.port_A" (exposed)
            comp, _, port = ref.rpartition(".")
            if comp not in self.components:
                raise ModelError(f"system '{self.name}': unknown connection target '{ref}': "
                                 f"no component '{comp}'")
            c = self.components[comp]
            ports = {**c.ports, **c.exposed}
            if port not in ports:
                raise ModelError(f"system '{self.name}': unknown connection target '{ref}': "
                                 f"component '{comp}' has ports {', '.join(ports) or 'none'}")
            return ports[port]
        if isinstance(ref, sp.Symbol):
            for c in self.components.values():
                for p in c.ports.values():
                    if isinstance(p, RealInput) and p.v == ref:
                        return p
        raise ModelError(f"system '{self.name}': unknown connection target {ref!r}; give a "
                         "connector or its name 'component.port'")


def _symbols(tree) -> set:
    """Every variable and parameter symbol of the components in ``tree``."""
    out = set()
    for c in tree:
        out.update(v.symbol for v in c.all_vars())
        out.update(info.symbol for info in c.params.values())
    return out
