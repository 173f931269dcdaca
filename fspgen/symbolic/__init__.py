"""The expression language: tokens, programs, evaluators, the sympy bridge."""

from .evaluate import compile_program, evaluate, finish, interpret
from .program import Node, Program, parse_expression, to_infix, to_prefix
from .tokens import DEFAULT_CONSTANTS, OPERATORS, Library

__all__ = ["DEFAULT_CONSTANTS", "OPERATORS", "Library", "Node", "Program", "compile_program", "evaluate",
           "finish", "interpret", "parse_expression", "to_infix", "to_prefix"]
