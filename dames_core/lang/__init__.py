"""The DAMES expression language (thesis 4.2): #uscons, #usload and #drive.

``lexer`` -> ``parser`` (a checked tree) -> ``codegen`` (one compiled Python
function per section) and ``derive`` (sympy derivatives of tc/sc); ``usercode``
puts them together behind the contract of docs/design.md.  See docs/language.md.
"""
from .codegen import MAX_JUMPS, CompiledSection, compile_section
from .names import FUNCTIONS, KEYWORDS, RESERVED, VARIABLES
from .parser import parse_section, section_locals
from .usercode import UserCode, check_model_code, derivative_report

__all__ = ["UserCode", "check_model_code", "derivative_report", "compile_section",
           "CompiledSection", "parse_section", "section_locals", "MAX_JUMPS", "VARIABLES",
           "FUNCTIONS", "KEYWORDS", "RESERVED"]
# dames_core.lang.derive (sympy, ~1.5 s to import) is loaded only when a run derives.

