"""The parser: a code section's text -> a checked syntax tree.

Hand-written recursive descent over the tokens of one line at a time.  Every
name is resolved and type-checked here (numbers versus conditions, index
counts, who may write what), so later stages only see correct trees.  Errors
are collected, one per bad line, so a user sees all of them at once.

A name that is not reserved (names.RESERVED) is a local variable of its section
(``Local``).  After the parse, :func:`_check_locals` proves that every local is
assigned on every path (through if/else, goto and return) before it is read, so
the code generator and the derivation may read a local without a default.

Precedence, loosest first:  ``|``,  ``&``,  comparisons (``= <> < > <= >=``,
not chainable),  ``+ -``,  ``* /``,  unary ``- +``,  ``( )`` / calls.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from ..errors import LanguageError
from .lexer import Token, section_lines, tokenize_line
from .names import (FUNCTION_HELP, FUNCTIONS, KEYWORDS, RESERVED, VARIABLES, readable_in,
                    reserved_as, suggestion)

#: deepest nesting of brackets, calls and unary signs in one expression
MAX_NESTING = 40
#: deepest syntax tree of one expression (long chains of + count too)
MAX_DEPTH = 400
#: deepest nesting of if blocks
MAX_IF_NESTING = 15

COMPARISONS = ("=", "<>", "<", ">", "<=", ">=")


# -- the tree -------------------------------------------------------------------------------

@dataclass(slots=True)
class Num:
    value: float
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Ref:
    """A variable: ``tm``, ``ti(2)``, ``ptc(i, j)``."""
    name: str
    index: tuple
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Local:
    """A local variable of the section: ``r`` (no index; any name that is not reserved)."""
    name: str
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Call:
    fn: str
    args: tuple
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Unary:
    op: str
    operand: object
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Bin:
    """Arithmetic (``+ - * /``), comparison or logic (``& |``)."""
    op: str
    left: object
    right: object
    line: int
    col: int
    depth: int = 1


@dataclass(slots=True)
class Assign:
    target: object     # Ref or Local
    expr: object
    line: int
    col: int


@dataclass(slots=True)
class Goto:
    label: int
    line: int
    col: int


@dataclass(slots=True)
class Label:
    label: int
    line: int
    col: int


@dataclass(slots=True)
class If:
    cond: object
    then: list
    orelse: list
    line: int
    col: int


@dataclass(slots=True)
class Return:
    line: int
    col: int


@dataclass
class Section:
    """A parsed section; ``body`` holds labels only at its top level."""
    name: str
    body: list
    labels: dict = field(default_factory=dict)     # label -> Label
    written: set = field(default_factory=set)      # names assigned somewhere
    first_write: dict = field(default_factory=dict)  # name -> (line, col) of its first write
    locals: dict = field(default_factory=dict)     # local name -> (line, col), first in text


def is_condition(node) -> bool:
    return isinstance(node, Bin) and (node.op in COMPARISONS or node.op in "&|")


# -- expressions ----------------------------------------------------------------------------

class _Line:
    """Parses the tokens of one line."""

    def __init__(self, toks, section, M, npc):
        self.toks, self.pos = toks, 0
        self.section, self.M, self.npc = section, M, npc
        self.nesting = 0

    # token helpers
    @property
    def tok(self) -> Token:
        return self.toks[self.pos]

    def next(self) -> Token:
        t = self.toks[self.pos]
        self.pos += 1
        return t

    def at(self, text) -> bool:
        return self.tok.kind in ("op", "name") and self.tok.text == text

    def error(self, message, tok=None):
        tok = tok or self.tok
        return LanguageError(message, section=self.section, line=tok.line, column=tok.col)

    def expect(self, text, what=None):
        if not self.at(text):
            raise self.error(f"expected {what or repr(text)}, found {_show(self.tok)}")
        return self.next()

    def expect_eol(self, after):
        if self.tok.kind != "eol":
            raise self.error(f"expected the end of the line after {after}, found "
                             f"{_show(self.tok)} (one statement a line)")

    # grammar
    def expression(self):
        return self._or()

    def number(self, what):
        node = self.expression()
        if is_condition(node):
            raise LanguageError(f"{what} must be a number, not a condition", section=self.section,
                                line=node.line, column=node.col)
        return node

    def condition(self, what):
        node = self.expression()
        if not is_condition(node):
            raise LanguageError(f"{what} must be a condition (a comparison such as x>0, "
                                f"joined by & or |)", section=self.section, line=node.line,
                                column=node.col)
        return node

    def _binary(self, ops, operand, want_cond, chain=True):
        left = operand()
        while self.tok.kind == "op" and self.tok.text in ops:
            t = self.next()
            right = operand()
            for side in (left, right):
                if is_condition(side) != want_cond:
                    kind = "a condition" if want_cond else "a number"
                    raise LanguageError(f"the operands of '{t.text}' must be {kind}",
                                        section=self.section, line=side.line, column=side.col)
            left = self._node(Bin(t.text, left, right, t.line, t.col), left, right)
            if not chain and self.tok.kind == "op" and self.tok.text in ops:
                raise self.error("comparisons cannot be chained: write (a<b) & (b<c)")
        return left

    def _node(self, node, *kids):
        node.depth = 1 + max(k.depth for k in kids)
        if node.depth > MAX_DEPTH:
            raise self.error("the expression is too long or too deeply nested; split it "
                             "over several statements")
        return node

    def _or(self):
        return self._binary(("|",), self._and, True)

    def _and(self):
        return self._binary(("&",), self._compare, True)

    def _compare(self):
        return self._binary(COMPARISONS, self._sum, False, chain=False)

    def _sum(self):
        return self._binary(("+", "-"), self._term, False)

    def _term(self):
        return self._binary(("*", "/"), self._unary, False)

    def _nest(self):
        self.nesting += 1
        if self.nesting > MAX_NESTING:
            raise self.error(f"brackets, calls and signs are nested more than {MAX_NESTING} "
                             f"deep")

    def _unary(self):
        if self.tok.kind == "op" and self.tok.text in "-+":
            t = self.next()
            self._nest()
            operand = self._unary()
            self.nesting -= 1
            if is_condition(operand):
                raise self.error(f"'{t.text}' needs a number, not a condition", t)
            return self._node(Unary(t.text, operand, t.line, t.col), operand)
        return self._primary()

    def _primary(self):
        t = self.tok
        if t.kind == "num":
            self.next()
            return Num(t.value, t.line, t.col)
        if t.kind == "op" and t.text == "(":
            self.next()
            self._nest()
            node = self.expression()
            self.nesting -= 1
            self.expect(")", "')'")
            return node
        if t.kind == "name":
            self.next()
            return self._named(t)
        raise self.error(f"expected a number, a name or '(', found {_show(t)}")

    def _args(self, t, what):
        self.expect("(", f"'(' after {what}")
        self._nest()
        args = [self.number(f"an argument of {t.text}")]
        while self.at(","):
            self.next()
            args.append(self.number(f"an argument of {t.text}"))
        self.nesting -= 1
        self.expect(")", "')' or ','")
        return tuple(args)

    def _named(self, t):
        name = t.text
        if name in FUNCTIONS:
            if not self.at("("):
                raise self.error(f"{name} is a function: write {name}"
                                 f"{FUNCTION_HELP[name][0][len(name):]}", t)
            args = self._args(t, name)
            if len(args) != FUNCTIONS[name]:
                want = FUNCTIONS[name]
                raise self.error(f"{name} takes {want} argument{'s' * (want > 1)}, "
                                 f"got {len(args)}", t)
            return self._node(Call(name, args, t.line, t.col), *args)
        if name in KEYWORDS:
            raise self.error(f"'{name}' must begin its own line", t)
        if name not in VARIABLES:
            return self.local(t)
        return self.reference(t, writing=False)

    def local(self, t):
        """A local variable named by token ``t`` (not reserved): it takes no index."""
        if self.at("("):
            raise self.error(f"unknown name '{t.text}'"
                             + (suggestion(t.text, self.section, indexed=True) or
                                " (not a function or an indexed variable of the language; "
                                "a local variable takes no index)"), t)
        return Local(t.text, t.line, t.col)

    def reference(self, t, writing):
        """A variable named by token ``t``, its indices parsed and checked."""
        name, sec = t.text, self.section
        var = VARIABLES[name]
        try:
            return self._reference(t, var, writing)
        except LanguageError as e:
            if self.toks[self.pos - 1] is t and not self.at("("):   # bare: meant as a local?
                e = LanguageError(f"{e.message}; {name} is a reserved name, so it cannot be "
                                  f"a local variable", section=sec, line=e.line,
                                  column=e.column)
            raise e from None

    def _reference(self, t, var, writing):
        name, sec = t.text, self.section
        if writing and sec not in var.writable_in:
            if var.kind == "input":
                where = (" except in #" + ", #".join(var.writable_in)) if var.writable_in else ""
                raise self.error(f"{name} is read-only{where} ({var.meaning})", t)
            raise self.error(f"{name} cannot be assigned in #{sec}: it belongs to "
                             f"#{var.writable_in[0]}", t)
        if not readable_in(var, sec):
            raise self.error(f"{name} cannot be used in #{sec}: it belongs to "
                             f"#{var.writable_in[0]}", t)
        index = ()
        if self.at("("):
            if var.rank == 0:
                raise self.error(f"{name} takes no index", self.tok)
            index = self._args(t, name)
        if len(index) != var.rank:
            raise self.error(f"{name} needs {var.rank} ind{'ices' if var.rank > 1 else 'ex'}: "
                             f"write {var.signature()}", t)
        for k, ix in enumerate(index):
            self._check_constant_index(var, k, ix)
        return self._node(Ref(name, index, t.line, t.col), *index) if index else \
            Ref(name, index, t.line, t.col)

    def _check_constant_index(self, var, k, ix):
        if not isinstance(ix, Num):
            return   # checked when it runs
        v = ix.value
        err = None
        if v != int(v) or v < 1:
            err = f"an index must be a whole number from 1 up, got {_fmt(v)}"
        elif k in var.coord_axis and self.M is not None and v > self.M:
            err = f"{var.name}: coordinate {_fmt(v)} does not exist (there are {self.M})"
        elif var.name == "fpc" and self.npc is not None and v > self.npc:
            err = (f"fpc({_fmt(v)}): there are {self.npc} primary coordinates, so "
                   f"fpc(1) .. fpc({self.npc})")
        if err:
            raise LanguageError(err, section=self.section, line=ix.line, column=ix.col)


def _fmt(v: float) -> str:
    return str(int(v)) if v == int(v) else repr(v)


def _show(t: Token) -> str:
    return "the end of the line" if t.kind == "eol" else f"'{t.text}'"


# -- statements and blocks ------------------------------------------------------------------

@dataclass
class _Frame:
    node: If
    chained: bool        # this if came straight after an else (an else-if)
    in_else: bool = False


def _line_kind(toks) -> str:
    t = toks[0]
    if t.kind == "name" and t.text in ("if", "else", "endif") and \
            (t.text != "if" or toks[1].text == "("):
        return t.text
    return "other"


def parse_section(text: str, section: str, M: int | None = None, npc: int | None = None):
    """(Section, errors): the checked tree and every error found (a list)."""
    section = section.lstrip("#").lower()
    errors, lines = [], []
    try:
        raw_lines = section_lines(text, section)
    except LanguageError as e:
        return Section(section, []), [e]
    for no, raw in raw_lines:
        try:
            lines.append(tokenize_line(raw, no, section))
        except LanguageError as e:
            errors.append(e)
    kinds = [_line_kind(t) for t in lines]
    # endifs and ifs still to come after each line, for the else-if chaining rule
    ifs_after, endifs_after = [0] * len(lines), [0] * len(lines)
    for i in range(len(lines) - 2, -1, -1):
        ifs_after[i] = ifs_after[i + 1] + (kinds[i + 1] == "if")
        endifs_after[i] = endifs_after[i + 1] + (kinds[i + 1] == "endif")

    sec = Section(section, [])
    stack: list = []
    gotos = []
    after_else = False
    broken = set()     # locals assigned on a line with an error: not reported as unassigned

    def block():
        if not stack:
            return sec.body
        f = stack[-1]
        return f.node.orelse if f.in_else else f.node.then

    for i, toks in enumerate(lines):
        head = toks[0]
        p = _Line(toks, section, M, npc)
        kind = kinds[i]
        chained, after_else = after_else, False
        try:
            if head.kind == "name" and head.text in KEYWORDS and toks[1].text == "=":
                raise p.error(f"'{head.text}' is {reserved_as(head.text)}, a reserved name: "
                              f"it cannot be a local variable", head)
            if kind == "if":
                node = If(None, [], [], head.line, head.col)
                block().append(node)
                stack.append(_Frame(node, chained))
                if len(stack) > MAX_IF_NESTING:
                    raise p.error(f"if blocks are nested more than {MAX_IF_NESTING} deep",
                                  head)
                p.next()
                p.expect("(")
                p.pos -= 1     # the condition's own brackets: if((a)&(b)) and if(a)
                node.cond = p.condition("the if condition")
                p.expect_eol("if(...)")
            elif kind == "else":
                p.next()
                if p.at("if"):
                    raise p.error("write the if(...) of an else-if on the next line")
                p.expect_eol("else")
                if not stack:
                    raise p.error("else without a matching if", head)
                if stack[-1].in_else:
                    raise p.error(f"a second else for the if at line {stack[-1].node.line}",
                                  head)
                stack[-1].in_else = True
                after_else = True
            elif kind == "endif":
                p.next()
                p.expect_eol("endif")
                if not stack:
                    raise p.error("endif without a matching if", head)
                for _ in range(_endifs_closed(stack, ifs_after[i], endifs_after[i])):
                    stack.pop()
            else:
                stmt = _statement(p, sec)
                if isinstance(stmt, Label):
                    if stack:
                        raise p.error(f"label {stmt.label}: is inside the if block of line "
                                      f"{stack[0].node.line}; labels must stand outside if "
                                      f"... endif", head)
                    if stmt.label in sec.labels:
                        raise p.error(f"label {stmt.label}: is defined twice (first at line "
                                      f"{sec.labels[stmt.label].line})", head)
                    sec.labels[stmt.label] = stmt
                if isinstance(stmt, Goto):
                    gotos.append(stmt)
                block().append(stmt)
        except LanguageError as e:
            errors.append(e)
            if head.kind == "name" and head.text not in RESERVED and toks[1].text == "=":
                broken.add(head.text)
        except RecursionError:   # a deep stack already (e.g. called from a GUI callback)
            errors.append(LanguageError("the statement is nested too deeply", section=section,
                                        line=head.line, column=head.col))
    for f in stack:
        errors.append(LanguageError(f"the if at line {f.node.line} has no endif",
                                    section=section, line=f.node.line, column=f.node.col))
    for g in gotos:
        if g.label not in sec.labels:
            have = ", ".join(f"{k}:" for k in sorted(sec.labels)) or "none"
            errors.append(LanguageError(f"goto {g.label}: there is no label {g.label}: "
                                        f"(labels here: {have})", section=section,
                                        line=g.line, column=g.col))
    try:
        errors += _check_locals(sec, broken)
    except RecursionError:   # ifs nested past the limit (reported above) on a deep stack
        pass
    errors.sort(key=lambda e: (e.line or 0, e.column or 0))
    return sec, errors


def section_locals(text: str, section: str) -> dict:
    """{local name: line of its first assignment} of a section's text, errors or not
    (what parses of it: for the editor's variables list)."""
    return {n: line for n, (line, _) in parse_section(text, section)[0].locals.items()}


def _endifs_closed(stack, ifs_after, endifs_after) -> int:
    """How many open ifs an endif closes (the else-if chaining rule, docs/language.md).

    Plain nesting closes one.  An endif ending an else-if chain closes the chain's
    enclosing ifs too when the endifs left would be too few otherwise.
    """
    chain = 1
    while chain < len(stack) and stack[-chain].chained:
        chain += 1
    need = (len(stack) - 1) + ifs_after
    short = need - endifs_after
    return 1 + min(chain - 1, short) if short > 0 else 1


def _statement(p: _Line, sec: Section):
    t = p.tok
    if t.kind == "num":
        p.next()
        p.expect(":", "':' after a label number")
        p.expect_eol("a label")
        return Label(_label(p, t), t.line, t.col)
    if t.kind != "name":
        raise p.error(f"a statement begins with a name, found {_show(t)}")
    if t.text == "goto":
        p.next()
        n = p.tok
        if n.kind != "num":
            raise p.error(f"goto needs a label number, found {_show(n)}")
        p.next()
        p.expect_eol("goto")
        return Goto(_label(p, n), t.line, t.col)
    if t.text == "return":
        p.next()
        p.expect_eol("return")
        return Return(t.line, t.col)
    if t.text == "if":
        raise p.error("write the condition in brackets: if(condition)")
    if t.text in KEYWORDS:
        raise p.error(f"'{t.text}' is misplaced here")
    p.next()
    if t.text in FUNCTIONS:
        raise p.error(f"{t.text} is a function, a reserved name: it cannot be assigned or be "
                      f"a local variable", t)
    target = p.reference(t, writing=True) if t.text in VARIABLES else p.local(t)
    p.expect("=", "'=' (an assignment)")
    expr = p.number(f"the value assigned to {t.text}")
    p.expect_eol("the expression")
    if isinstance(target, Local):
        sec.locals.setdefault(target.name, (t.line, t.col))
    else:
        sec.written.add(target.name)
        sec.first_write.setdefault(target.name, (t.line, t.col))
    return Assign(target, expr, t.line, t.col)


def _label(p: _Line, t: Token) -> int:
    if t.value != int(t.value) or "." in t.text or "e" in t.text.lower():
        raise p.error(f"a label is a whole number, got {t.text}", t)
    return int(t.value)


# -- locals: assigned on every path before they are read ------------------------------------

def local_reads(node):
    """Every local variable read in an expression (indices included), left to right."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, Local):
            yield n
        elif isinstance(n, Ref):
            stack.extend(reversed(n.index))
        elif isinstance(n, Unary):
            stack.append(n.operand)
        elif isinstance(n, Bin):
            stack += [n.right, n.left]
        elif isinstance(n, Call):
            stack.extend(reversed(n.args))


def _reads(s):
    """The expressions statement ``s`` evaluates before it assigns (target indices first)."""
    if isinstance(s, Assign):
        return (*(s.target.index if isinstance(s.target, Ref) else ()), s.expr)
    if isinstance(s, If):
        return (s.cond,)
    return ()


def _check_locals(sec: Section, broken=frozenset()) -> list:
    """The errors of locals read before they are assigned, one per name and line.

    A must-be-assigned data flow over the section: the set of locals assigned on
    *every* path to a point (the intersection where paths meet: after an if/else, at a
    label reached by falling through and by gotos, backward ones included).  Code that
    no path reaches is not checked for it.  Locals in ``broken`` (assigned on a line
    with an error) count as assigned everywhere, so one mistake gives one error.
    """
    errors, seen = [], set()

    def report(node, message):
        if (node.name, node.line) not in seen:
            seen.add((node.name, node.line))
            errors.append(LanguageError(message, section=sec.name, line=node.line,
                                        column=node.col))

    # a local never assigned anywhere: a misspelling, or an unknown name (even unreached)
    assigned = set(sec.locals) | set(broken)
    read = set()
    for s in walk(sec.body):
        for e in _reads(s):
            for r in local_reads(e):
                read.add(r.name)
                if r.name not in assigned:
                    report(r, f"unknown name '{r.name}'" + (
                        suggestion(r.name, sec.name, local=sec.locals) or
                        f": it is not a DAMES name, and no local variable {r.name} is "
                        f"assigned in #{sec.name}"))
    # a local assigned and never read, named like a reserved name: a misspelt output
    # (``ntcc = 1`` would otherwise leave ntc at 0 without a word)
    for name, (line, col) in sec.locals.items():
        near = "" if name in read else suggestion(name, sec.name)
        if near:
            errors.append(LanguageError(
                f"{name} is assigned but never used{near}: a name that is not reserved is a "
                f"local variable of #{sec.name}", section=sec.name, line=line, column=col))
    if not sec.locals:
        return errors

    blocks = [[]]
    block_of = {}
    for s in sec.body:
        if isinstance(s, Label):
            block_of[s.label] = len(blocks)
            blocks.append([])
        else:
            blocks[-1].append(s)
    into = defaultdict(dict)    # block -> {the jump or fall-through into it: assigned set}
    base = frozenset(broken)

    def run(stmts, cur, check):
        """The locals assigned after stmts from ``cur`` (None: no path gets there)."""
        for s in stmts:
            if cur is None:
                return None
            if check:
                for e in _reads(s):
                    for r in local_reads(e):
                        if r.name in sec.locals and r.name not in cur:
                            report(r, _unassigned(r, sec.locals[r.name]))
            if isinstance(s, Assign):
                if isinstance(s.target, Local):
                    cur = cur | {s.target.name}
            elif isinstance(s, If):
                a, b = run(s.then, cur, check), run(s.orelse, cur, check)
                cur = b if a is None else a if b is None else a & b
            elif isinstance(s, Goto):
                into[block_of[s.label]][id(s)] = cur
                return None
            elif isinstance(s, Return):
                return None
        return cur

    def entry(k):
        arriving = [v for v in into[k].values() if v is not None]
        if k == 0:
            return base
        return frozenset.intersection(*arriving) if arriving else None

    # iterate to the fixed point (the sets only shrink), then once more to report
    while True:
        before = {k: dict(v) for k, v in into.items()}
        for k, blk in enumerate(blocks):
            out = run(blk, entry(k), False)
            if k + 1 < len(blocks):
                into[k + 1]["fall"] = out
        if {k: v for k, v in into.items() if v} == {k: v for k, v in before.items() if v}:
            break
    for k, blk in enumerate(blocks):
        run(blk, entry(k), True)
    return errors


def _unassigned(r: Local, first) -> str:
    line = first[0]
    if line < r.line:
        return (f"{r.name} may be used before it is assigned: line {line} assigns it, but "
                f"not on every path to here (assign it before the if, or in both branches)")
    return f"{r.name} is used before it is assigned (line {line})"


def walk(stmts):
    """Every statement, nested ones included, in order."""
    for s in stmts:
        yield s
        if isinstance(s, If):
            yield from walk(s.then)
            yield from walk(s.orelse)


def refs(node):
    """Every variable reference in an expression, indices included."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, Ref):
            yield n
            stack.extend(n.index)
        elif isinstance(n, Unary):
            stack.append(n.operand)
        elif isinstance(n, Bin):
            stack += [n.left, n.right]
        elif isinstance(n, Call):
            stack.extend(n.args)
