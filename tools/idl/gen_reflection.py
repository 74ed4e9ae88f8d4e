#!/usr/bin/env python3
"""Generate C++ reflection for SAGE's IDL message set (python3 stdlib only).

Parses the IDL subset used in idl/*.idl and writes, next to idlc's C output:
  traits.h      sage::msgs::MsgTraits<T>: DDS type name + topic descriptor per struct
  reflection.h  Prim, Visitor, TypeInfo, find_type(), all_types()
  reflection.cc one visit function per struct + the sorted type table

Supported subset (anything else is a hard error, so the generator never guesses):
  #include "x.idl" (searched next to the including file, then in -I dirs; each file parsed
  once), include guards (#ifndef/#define/#endif), #pragma (ignored); modules; @final structs
  (other annotations: @final/@topic/@nested/@unit/@range/@default/@verbatim are accepted,
  @appendable/@mutable/@key/@optional/@external are rejected); const declarations;
  primitive types (boolean char octet int8..uint64 short long "long long" unsigned ... float
  double); string and string<N>; fixed arrays T name[N][M]; sequence<T> and sequence<T, N>
  of primitives, strings and structs; struct references by scoped (a::b::C, ::a::b::C) or
  relative name (resolved outward from the current module, as IDL does).

Usage:
  gen_reflection.py --out-dir DIR [--header-prefix sage_msgs] [-I DIR]... FILE.idl...
"""

import argparse
import os
import re
import sys

# IDL primitive spelling -> (Prim enumerator, C type)
PRIMITIVES = {
    "boolean": ("kBool", "bool"),
    "char": ("kChar", "char"),
    "octet": ("kUInt8", "uint8_t"),
    "int8": ("kInt8", "int8_t"),
    "uint8": ("kUInt8", "uint8_t"),
    "int16": ("kInt16", "int16_t"),
    "short": ("kInt16", "int16_t"),
    "uint16": ("kUInt16", "uint16_t"),
    "unsigned short": ("kUInt16", "uint16_t"),
    "int32": ("kInt32", "int32_t"),
    "long": ("kInt32", "int32_t"),
    "uint32": ("kUInt32", "uint32_t"),
    "unsigned long": ("kUInt32", "uint32_t"),
    "int64": ("kInt64", "int64_t"),
    "long long": ("kInt64", "int64_t"),
    "uint64": ("kUInt64", "uint64_t"),
    "unsigned long long": ("kUInt64", "uint64_t"),
    "float": ("kFloat", "float"),
    "double": ("kDouble", "double"),
}

ACCEPTED_ANNOTATIONS = {"final", "topic", "nested", "unit", "range", "default", "verbatim",
                        "min", "max", "default_nested"}
REJECTED_ANNOTATIONS = {"appendable", "mutable", "key", "optional", "external", "extensibility",
                        "id", "autoid", "hashid", "must_understand", "bit_bound", "try_construct"}

# Member names that would break the generated C (idlc output) or our C++ that reads it.
C_CXX_KEYWORDS = set("""
alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t
char32_t class compl concept const consteval constexpr constinit const_cast continue co_await
co_return co_yield decltype default delete do double dynamic_cast else enum explicit export
extern false float for friend goto if inline int long mutable namespace new noexcept not not_eq
nullptr operator or or_eq private protected public register reinterpret_cast requires restrict
return short signed sizeof static static_assert static_cast struct switch template this
thread_local throw true try typedef typeid typename union unsigned using virtual void volatile
wchar_t while xor xor_eq _Bool _Complex _Imaginary
""".split())


class IdlError(Exception):
    pass


# --------------------------------------------------------------------------------------------
# Lexer

TOKEN_RE = re.compile(r"""
    (?P<ws>\s+)
  | (?P<string>"(?:[^"\\\n]|\\.)*")
  | (?P<char>'(?:[^'\\\n]|\\.)+')
  | (?P<number>0[xX][0-9a-fA-F]+|\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|\d+(?:[eE][+-]?\d+)?)
  | (?P<scope>::)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[{}();<>\[\],=@:+\-*/%|&^~])
""", re.VERBOSE)


class Token:
    __slots__ = ("kind", "text", "file", "line")

    def __init__(self, kind, text, file, line):
        self.kind, self.text, self.file, self.line = kind, text, file, line

    def where(self):
        return f"{self.file}:{self.line}"


def strip_comments(text):
    """Remove // and /* */ comments, keeping newlines (line numbers) and string literals."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(text[i:j + 1])
            i = j + 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            if j < 0:
                raise IdlError("unterminated /* comment")
            out.append("\n" * text.count("\n", i, j))
            i = j + 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


# --------------------------------------------------------------------------------------------
# Model

class TypeRef:
    """A member type: primitive, string, struct reference or sequence."""

    def __init__(self, kind, name=None, elem=None, bound=None):
        self.kind = kind      # "prim" | "string" | "struct" | "sequence"
        self.name = name      # prim spelling, or struct name as written / resolved Struct
        self.elem = elem      # TypeRef for sequences
        self.bound = bound    # string / sequence bound (None = unbounded)
        self.struct = None    # resolved Struct for kind == "struct"

    def idl(self):
        if self.kind == "prim":
            return self.name
        if self.kind == "string":
            return "string" if self.bound is None else f"string<{self.bound}>"
        if self.kind == "struct":
            return self.struct.scoped if self.struct else self.name
        b = "" if self.bound is None else f", {self.bound}"
        return f"sequence<{self.elem.idl()}{b}>"


class Member:
    def __init__(self, type_ref, idl_name, dims, token):
        self.type = type_ref
        self.idl_name = idl_name
        # IDL escaped identifiers: a leading underscore is dropped (IDL 4.2, 7.2.3.1).
        self.name = idl_name[1:] if idl_name.startswith("_") else idl_name
        self.dims = dims
        self.token = token


class Struct:
    def __init__(self, scope, name, file, token):
        self.scope = list(scope)
        self.name = name
        self.file = file
        self.token = token
        self.members = []

    @property
    def scoped(self):
        return "::".join(self.scope + [self.name])

    @property
    def c_name(self):
        return "_".join(self.scope + [self.name])

    @property
    def desc(self):
        return self.c_name + "_desc"


# --------------------------------------------------------------------------------------------
# Parser

class Parser:
    def __init__(self, include_dirs):
        self.include_dirs = include_dirs
        self.parsed_files = set()
        self.file_order = []          # IDL files in dependency order (includes first)
        self.structs = {}             # scoped name -> Struct
        self.struct_order = []
        self.modules = set()          # scoped module names
        self.constants = {}

    # ---- files and preprocessor
    def parse_file(self, path):
        path = os.path.realpath(path)
        if path in self.parsed_files:
            return
        self.parsed_files.add(path)
        try:
            with open(path, encoding="utf-8") as f:
                raw = f.read()
        except OSError as e:
            raise IdlError(f"cannot read {path}: {e}") from e
        try:
            text = strip_comments(raw)
        except IdlError as e:
            raise IdlError(f"{path}: {e}") from e
        body_lines = []
        for lineno, line in enumerate(text.split("\n"), 1):
            s = line.strip()
            if not s.startswith("#"):
                body_lines.append(line)
                continue
            body_lines.append("")
            directive = s[1:].strip()
            m = re.match(r'include\s*[<"]([^">]+)[">]\s*$', directive)
            if m:
                self.parse_file(self.find_include(m.group(1), path, lineno))
            elif re.match(r"(ifndef|define|endif|pragma)\b", directive):
                pass  # include guards; #pragma keylist etc. carry no layout
            else:
                raise IdlError(f"{path}:{lineno}: unsupported preprocessor directive '#{directive}'")
        self.tokens = self.tokenize("\n".join(body_lines), path)
        self.pos = 0
        self.file = path
        self.parse_definitions([], top=True)
        self.file_order.append(path)

    def find_include(self, name, including, lineno):
        for d in [os.path.dirname(including)] + self.include_dirs:
            p = os.path.join(d, name)
            if os.path.isfile(p):
                return p
        raise IdlError(f"{including}:{lineno}: include \"{name}\" not found")

    @staticmethod
    def tokenize(text, path):
        tokens, line, pos = [], 1, 0
        while pos < len(text):
            m = TOKEN_RE.match(text, pos)
            if not m:
                raise IdlError(f"{path}:{line}: unexpected character {text[pos]!r}")
            kind = m.lastgroup
            if kind != "ws":
                tokens.append(Token(kind, m.group(), path, line))
            line += m.group().count("\n")
            pos = m.end()
        tokens.append(Token("eof", "", path, line))
        return tokens

    # ---- token helpers
    def peek(self, k=0):
        return self.tokens[min(self.pos + k, len(self.tokens) - 1)]

    def next(self):
        t = self.peek()
        self.pos += 1
        return t

    def expect(self, text):
        t = self.next()
        if t.text != text:
            raise IdlError(f"{t.where()}: expected '{text}', got '{t.text or 'end of file'}'")
        return t

    def ident(self):
        t = self.next()
        if t.kind != "ident":
            raise IdlError(f"{t.where()}: expected an identifier, got '{t.text}'")
        return t.text

    # ---- grammar
    def parse_definitions(self, scope, top):
        while True:
            t = self.peek()
            if t.kind == "eof":
                if not top:
                    raise IdlError(f"{t.where()}: unexpected end of file in module")
                return
            if t.text == "}":
                if top:
                    raise IdlError(f"{t.where()}: unbalanced '}}'")
                return
            annotations = self.parse_annotations()
            t = self.peek()
            if t.text == "module":
                if annotations:
                    raise IdlError(f"{t.where()}: annotations on modules are not supported")
                self.next()
                name = self.ident()
                self.modules.add("::".join(scope + [name]))
                self.expect("{")
                self.parse_definitions(scope + [name], top=False)
                self.expect("}")
                self.expect(";")
            elif t.text == "struct":
                self.parse_struct(scope, annotations)
            elif t.text == "const":
                self.parse_const(scope)
            elif t.text in ("typedef", "enum", "union", "bitmask", "bitset", "interface",
                            "valuetype", "native", "exception"):
                raise IdlError(f"{t.where()}: '{t.text}' is outside the supported IDL subset")
            else:
                raise IdlError(f"{t.where()}: unexpected '{t.text}'")

    def parse_annotations(self):
        annotations = []
        while self.peek().text == "@":
            at = self.next()
            name = self.ident()
            if self.peek().text == "(":
                depth = 0
                while True:
                    t = self.next()
                    if t.kind == "eof":
                        raise IdlError(f"{at.where()}: unterminated annotation @{name}(")
                    depth += {"(": 1, ")": -1}.get(t.text, 0)
                    if depth == 0:
                        break
            if name in REJECTED_ANNOTATIONS:
                raise IdlError(f"{at.where()}: @{name} is not allowed: SAGE types are @final "
                               "and keyless (XCDR1, ROS 2 compatible)")
            if name not in ACCEPTED_ANNOTATIONS:
                raise IdlError(f"{at.where()}: unknown annotation @{name}")
            annotations.append(name)
        return annotations

    def parse_struct(self, scope, annotations):
        tok = self.expect("struct")
        name = self.ident()
        if self.peek().text == ";":
            raise IdlError(f"{tok.where()}: forward declarations are not supported")
        if self.peek().text == ":":
            raise IdlError(f"{tok.where()}: struct inheritance is not supported")
        if "final" not in annotations:
            raise IdlError(f"{tok.where()}: struct {name} must be annotated @final explicitly")
        s = Struct(scope, name, self.file, tok)
        if s.scoped in self.structs:
            raise IdlError(f"{tok.where()}: struct {s.scoped} defined twice")
        self.expect("{")
        seen = set()
        while self.peek().text != "}":
            self.parse_annotations()
            type_ref = self.parse_type(scope)
            while True:
                mtok = self.peek()
                mname = self.ident()
                dims = []
                while self.peek().text == "[":
                    self.next()
                    dims.append(self.parse_positive_int())
                    self.expect("]")
                m = Member(type_ref, mname, dims, mtok)
                if m.name in C_CXX_KEYWORDS:
                    raise IdlError(f"{mtok.where()}: member name '{m.name}' is a C/C++ keyword")
                if m.name.lower() in seen:
                    raise IdlError(f"{mtok.where()}: duplicate member '{m.name}' in {name}")
                seen.add(m.name.lower())
                s.members.append(m)
                if self.peek().text == ",":
                    self.next()
                    continue
                break
            self.expect(";")
        self.expect("}")
        self.expect(";")
        if not s.members:
            raise IdlError(f"{tok.where()}: empty struct {name}")
        self.structs[s.scoped] = s
        self.struct_order.append(s)

    def parse_const(self, scope):
        self.expect("const")
        self.parse_type(scope, allow_struct=False)
        name = self.ident()
        self.expect("=")
        value = []
        while self.peek().text != ";":
            t = self.next()
            if t.kind == "eof":
                raise IdlError(f"{t.where()}: unterminated const {name}")
            value.append(t.text)
        self.expect(";")
        self.constants["::".join(scope + [name])] = " ".join(value)

    def parse_positive_int(self):
        t = self.next()
        if t.kind != "number" or not re.fullmatch(r"\d+|0[xX][0-9a-fA-F]+", t.text):
            raise IdlError(f"{t.where()}: expected an integer literal (named constants as bounds "
                           f"are not supported), got '{t.text}'")
        v = int(t.text, 0)
        if v <= 0:
            raise IdlError(f"{t.where()}: bound must be positive")
        return v

    def parse_type(self, scope, allow_struct=True):
        t = self.peek()
        if t.text == "sequence":
            self.next()
            self.expect("<")
            elem = self.parse_type(scope)
            bound = None
            if self.peek().text == ",":
                self.next()
                bound = self.parse_positive_int()
            self.expect(">")
            if elem.kind == "sequence":
                raise IdlError(f"{t.where()}: sequences of sequences need a typedef "
                               "(not supported)")
            if elem.kind == "string" and elem.bound is not None:
                raise IdlError(f"{t.where()}: sequences of bounded strings are not supported")
            return TypeRef("sequence", elem=elem, bound=bound)
        if t.text == "string":
            self.next()
            bound = None
            if self.peek().text == "<":
                self.next()
                bound = self.parse_positive_int()
                self.expect(">")
            return TypeRef("string", bound=bound)
        if t.text in ("wstring", "wchar", "any", "fixed", "map", "Object"):
            raise IdlError(f"{t.where()}: type '{t.text}' is outside the supported IDL subset")
        # multi-word primitives
        words = []
        while self.peek().kind == "ident" and self.peek().text in ("unsigned", "long", "short"):
            words.append(self.next().text)
            if words[-1] == "short" or (len(words) >= 2 and words[-1] == "long"
                                         and words[-2] == "long"):
                break
        if words:
            spelling = " ".join(words)
            if spelling == "long" and self.peek().text == "double":
                raise IdlError(f"{t.where()}: 'long double' is not supported")
            if spelling not in PRIMITIVES:
                raise IdlError(f"{t.where()}: unsupported type '{spelling}'")
            return TypeRef("prim", name=spelling)
        if t.kind == "ident" and t.text in PRIMITIVES:
            self.next()
            return TypeRef("prim", name=t.text)
        # scoped name
        parts, absolute = [], False
        if self.peek().kind == "scope":
            self.next()
            absolute = True
        parts.append(self.ident())
        while self.peek().kind == "scope":
            self.next()
            parts.append(self.ident())
        if not allow_struct:
            raise IdlError(f"{t.where()}: const of type {'::'.join(parts)} is not supported")
        ref = TypeRef("struct", name="::".join(parts))
        ref.struct = self.resolve(parts, absolute, scope, t)
        return ref

    def resolve(self, parts, absolute, scope, tok):
        """IDL name lookup: try the current scope, then each enclosing scope."""
        scopes = [[]] if absolute else [scope[:i] for i in range(len(scope), -1, -1)]
        for sc in scopes:
            candidate = "::".join(sc + parts)
            if candidate in self.structs:
                return self.structs[candidate]
        raise IdlError(f"{tok.where()}: unknown type '{'::'.join(parts)}' (only structs defined "
                       "earlier, in this file or an included one, can be referenced)")


# --------------------------------------------------------------------------------------------
# Code generation

BANNER = ("// Generated by tools/idl/gen_reflection.py from the IDL files in idl/. Do not edit.\n"
          "// NOLINTBEGIN\n")
BANNER_END = "// NOLINTEND\n"


def cxx_string(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


# IDL primitive spelling -> ROS 2 .msg type
ROS2_PRIMITIVES = {
    "boolean": "bool", "char": "char", "octet": "byte", "int8": "int8", "uint8": "uint8",
    "int16": "int16", "short": "int16", "uint16": "uint16", "unsigned short": "uint16",
    "int32": "int32", "long": "int32", "uint32": "uint32", "unsigned long": "uint32",
    "int64": "int64", "long long": "int64", "uint64": "uint64", "unsigned long long": "uint64",
    "float": "float32", "double": "float64",
}


def ros2_short_name(s):
    """pkg/Type of a struct: the first module, the name without the DDS mangling (dds_, _)."""
    name = s.name[:-1] if "dds_" in s.scope and s.name.endswith("_") else s.name
    return f"{s.scope[0]}/{name}"


def ros2_name(s):
    pkg, name = ros2_short_name(s).split("/")
    return f"{pkg}/msg/{name}"


def ros2_type(t):
    if t.kind == "prim":
        return ROS2_PRIMITIVES[t.name]
    if t.kind == "string":
        return "string" if t.bound is None else f"string<={t.bound}"
    if t.kind == "struct":
        return ros2_short_name(t.struct)
    return ros2_type(t.elem) + ("[]" if t.bound is None else f"[<={t.bound}]")


def ros2_definition(s):
    lines = []
    for m in s.members:
        typ = ros2_type(m.type)
        if m.dims:
            if m.type.kind == "sequence":
                raise IdlError(f"{m.token.where()}: arrays of sequences have no ROS 2 .msg form")
            n = 1
            for d in m.dims:
                n *= d
            typ += f"[{n}]"
        lines.append(f"{typ} {m.name}")
    return "\n".join(lines) + "\n"


def ros2msg(s):
    """The ros2msg schema text: s, then every struct it depends on (depth first, once)."""
    deps, seen = [], {s.scoped}

    def walk(st):
        for m in st.members:
            t = m.type.elem if m.type.kind == "sequence" else m.type
            if t.kind == "struct" and t.struct.scoped not in seen:
                seen.add(t.struct.scoped)
                deps.append(t.struct)
                walk(t.struct)
    walk(s)
    text = ros2_definition(s)
    for d in deps:
        text += "=" * 80 + "\nMSG: " + ros2_short_name(d) + "\n" + ros2_definition(d)
    return text


def emit_traits(p, headers):
    out = [BANNER, "#pragma once\n\n#include <dds/dds.h>\n\n#include <concepts>\n\n"]
    out += [f'#include "{h}"\n' for h in headers]
    out.append("""
namespace sage::msgs {

// Compile-time facts about one idlc-generated C message type.
template <class T>
struct MsgTraits;

// True for every generated message struct (has a MsgTraits specialisation).
template <class T>
concept DdsMessage = requires {
  { MsgTraits<T>::kTypeName } -> std::convertible_to<const char*>;
  { MsgTraits<T>::descriptor() } -> std::same_as<const dds_topic_descriptor_t*>;
};
""")
    for s in p.struct_order:
        out.append(f"""
template <>
struct MsgTraits<{s.c_name}> {{
  static constexpr const char* kTypeName = {cxx_string(s.scoped)};
  static const dds_topic_descriptor_t* descriptor() {{ return &{s.desc}; }}
}};
""")
    out.append("\n}  // namespace sage::msgs\n")
    out.append(BANNER_END)
    return "".join(out)


REFLECTION_H = """#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <span>
#include <string_view>

namespace sage::msgs {

// Primitive kinds as they appear in the idlc C structs (kString: char*, owned by the sample).
enum class Prim {
  kBool,
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat,
  kDouble,
  kChar,
  kString
};

// IDL spelling of a primitive ("boolean", "uint8", "double", "string", ...).
std::string_view prim_name(Prim p);
// Size of one element in the C sample (sizeof(char*) for kString).
size_t prim_size(Prim p);

// Walks one sample in declaration order. Implemented by printers (text, JSON) and by
// anything else that wants to inspect messages without knowing their types.
// Call sequence for a struct: begin_struct, then per member field() followed by exactly
// one of value / primitive_array / a nested struct visit / begin_struct_array..end_struct_array,
// then end_struct. Pointers are only valid during the call.
class Visitor {
 public:
  virtual ~Visitor() = default;
  virtual void begin_struct(std::string_view type_name) = 0;
  virtual void end_struct() = 0;
  // The next value belongs to this member.
  virtual void field(std::string_view name) = 0;
  // One primitive; v points at the C value (kString: const char* const*, may hold nullptr).
  virtual void value(Prim p, const void* v) = 0;
  // n contiguous primitives (fixed array or sequence; kString: array of char*). data may be
  // nullptr when n == 0.
  virtual void primitive_array(Prim p, const void* data, size_t n, bool is_sequence) = 0;
  // Followed by n struct visits (begin_struct..end_struct), then end_struct_array().
  virtual void begin_struct_array(size_t n, bool is_sequence) = 0;
  virtual void end_struct_array() = 0;
};

struct TypeInfo {
  std::string_view name;                     // ROS 2 / DDS type name, e.g. "std_msgs::msg::dds_::Header_"
  const dds_topic_descriptor_t* descriptor;  // idlc topic descriptor
  size_t sample_size;                        // sizeof the C struct
  void (*visit)(const void* sample, Visitor& v);
  // The ROS 2 interface name ("std_msgs/msg/Header") and its .msg definition with every
  // dependency appended (MCAP's ros2msg schema encoding: the top-level definition, then per
  // dependency a line of 80 '=', "MSG: pkg/Type" and its definition). Constants are left out
  // (they do not change the wire format).
  std::string_view ros2_name;
  std::string_view ros2msg;
};

// Type by DDS type name; nullptr if unknown.
const TypeInfo* find_type(std::string_view name);
// Every struct of the message set (each one is usable as a topic type), sorted by name.
std::span<const TypeInfo> all_types();

}  // namespace sage::msgs
"""


def member_code(m, struct_name):
    """C++ statements visiting member m of `s` (a const C struct reference)."""
    t = m.type
    acc = f"s.{m.name}"
    lines = [f"  v.field({cxx_string(m.name)});"]
    where = f"{m.token.where()}: member {struct_name}.{m.idl_name}"
    if m.dims:
        count = 1
        for d in m.dims:
            count *= d
        first = acc + "[0]" * len(m.dims)
        if t.kind == "prim":
            lines.append(f"  v.primitive_array(Prim::{PRIMITIVES[t.name][0]}, &{first}, {count}, false);")
        elif t.kind == "string" and t.bound is None:
            lines.append(f"  v.primitive_array(Prim::kString, &{first}, {count}, false);")
        elif t.kind == "struct":
            lines.append(f"  v.begin_struct_array({count}, false);")
            idx = "".join(f"[i{k}]" for k in range(len(m.dims)))
            indent = "  "
            for k, d in enumerate(m.dims):
                lines.append(f"{indent}for (size_t i{k} = 0; i{k} < {d}; ++i{k}) {{")
                indent += "  "
            lines.append(f"{indent}visit_{t.struct.c_name}({acc}{idx}, v);")
            for k in range(len(m.dims)):
                indent = indent[:-2]
                lines.append(f"{indent}}}")
            lines.append("  v.end_struct_array();")
        else:
            raise IdlError(f"{where}: arrays of {t.idl()} are not supported")
        return lines
    if t.kind == "prim":
        lines.append(f"  v.value(Prim::{PRIMITIVES[t.name][0]}, &{acc});")
    elif t.kind == "string":
        if t.bound is None:
            lines.append(f"  v.value(Prim::kString, &{acc});")
        else:  # idlc: char name[N + 1]
            lines.append(f"  {{\n    const char* str = {acc};\n    v.value(Prim::kString, &str);\n  }}")
    elif t.kind == "struct":
        lines.append(f"  visit_{t.struct.c_name}({acc}, v);")
    elif t.kind == "sequence":
        e = t.elem
        if e.kind == "prim":
            lines.append(f"  v.primitive_array(Prim::{PRIMITIVES[e.name][0]}, {acc}._buffer, "
                         f"{acc}._length, true);")
        elif e.kind == "string":
            lines.append(f"  v.primitive_array(Prim::kString, {acc}._buffer, {acc}._length, true);")
        elif e.kind == "struct":
            lines.append(f"  v.begin_struct_array({acc}._length, true);")
            lines.append(f"  for (uint32_t i = 0; i < {acc}._length; ++i) {{")
            lines.append(f"    visit_{e.struct.c_name}({acc}._buffer[i], v);")
            lines.append("  }")
            lines.append("  v.end_struct_array();")
        else:
            raise IdlError(f"{where}: {t.idl()} is not supported")
    else:
        raise IdlError(f"{where}: unsupported type")
    return lines


def emit_reflection_cc(p, headers, header_prefix):
    out = [BANNER, f'#include "{header_prefix}/reflection.h"\n\n',
           "#include <algorithm>\n#include <array>\n#include <cstdint>\n\n"]
    out += [f'#include "{h}"\n' for h in headers]
    out.append("\nnamespace sage::msgs {\nnamespace {\n\n")
    for s in p.struct_order:
        out.append(f"void visit_{s.c_name}(const {s.c_name}& s, Visitor& v);\n")
    for s in p.struct_order:
        out.append(f"\nvoid visit_{s.c_name}(const {s.c_name}& s, Visitor& v) {{\n")
        out.append(f"  v.begin_struct({cxx_string(s.scoped)});\n")
        for m in s.members:
            out.append("\n".join(member_code(m, s.scoped)) + "\n")
        out.append("  v.end_struct();\n}\n")
        out.append(f"\nvoid visit_erased_{s.c_name}(const void* sample, Visitor& v) {{\n"
                   f"  visit_{s.c_name}(*static_cast<const {s.c_name}*>(sample), v);\n}}\n")
    ordered = sorted(p.struct_order, key=lambda s: s.scoped)
    out.append(f"\nconst std::array<TypeInfo, {len(ordered)}> kTypes = {{{{\n")
    for s in ordered:
        out.append(f"    {{{cxx_string(s.scoped)}, &{s.desc}, sizeof({s.c_name}), "
                   f"&visit_erased_{s.c_name}, {cxx_string(ros2_name(s))},\n"
                   f"     {cxx_string(ros2msg(s))}}},\n")
    out.append("}};\n\n}  // namespace\n")
    out.append("""
std::string_view prim_name(Prim p) {
  switch (p) {
    case Prim::kBool: return "boolean";
    case Prim::kInt8: return "int8";
    case Prim::kUInt8: return "uint8";
    case Prim::kInt16: return "int16";
    case Prim::kUInt16: return "uint16";
    case Prim::kInt32: return "int32";
    case Prim::kUInt32: return "uint32";
    case Prim::kInt64: return "int64";
    case Prim::kUInt64: return "uint64";
    case Prim::kFloat: return "float";
    case Prim::kDouble: return "double";
    case Prim::kChar: return "char";
    case Prim::kString: return "string";
  }
  return "?";
}

size_t prim_size(Prim p) {
  switch (p) {
    case Prim::kBool: return sizeof(bool);
    case Prim::kInt8: return sizeof(int8_t);
    case Prim::kUInt8: return sizeof(uint8_t);
    case Prim::kInt16: return sizeof(int16_t);
    case Prim::kUInt16: return sizeof(uint16_t);
    case Prim::kInt32: return sizeof(int32_t);
    case Prim::kUInt32: return sizeof(uint32_t);
    case Prim::kInt64: return sizeof(int64_t);
    case Prim::kUInt64: return sizeof(uint64_t);
    case Prim::kFloat: return sizeof(float);
    case Prim::kDouble: return sizeof(double);
    case Prim::kChar: return sizeof(char);
    case Prim::kString: return sizeof(char*);
  }
  return 0;
}

const TypeInfo* find_type(std::string_view name) {
  const auto it = std::lower_bound(kTypes.begin(), kTypes.end(), name,
                                   [](const TypeInfo& t, std::string_view n) { return t.name < n; });
  return (it != kTypes.end() && it->name == name) ? &*it : nullptr;
}

std::span<const TypeInfo> all_types() { return kTypes; }

}  // namespace sage::msgs
""")
    out.append(BANNER_END)
    return "".join(out)


def write_file(path, content):
    """Always (re)write: the build tool compares timestamps with the IDL inputs."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(content)
    os.replace(tmp, path)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out-dir", required=True, help="directory for traits.h, reflection.h/.cc")
    ap.add_argument("--header-prefix", default="sage_msgs",
                    help="include prefix of the generated headers (default: sage_msgs)")
    ap.add_argument("-I", dest="include_dirs", action="append", default=[],
                    help="include search directory")
    ap.add_argument("idl", nargs="+", help="IDL files")
    args = ap.parse_args(argv)

    p = Parser([os.path.abspath(d) for d in args.include_dirs])
    try:
        for f in args.idl:
            p.parse_file(f)
        if not p.struct_order:
            raise IdlError("no structs found")
        names = [os.path.splitext(os.path.basename(f))[0] for f in p.file_order]
        headers = [f"{args.header_prefix}/{n}.h" for n in names]
        traits = emit_traits(p, headers)
        reflection_cc = emit_reflection_cc(p, headers, args.header_prefix)
    except IdlError as e:
        print(f"gen_reflection.py: error: {e}", file=sys.stderr)
        return 1
    os.makedirs(args.out_dir, exist_ok=True)
    write_file(os.path.join(args.out_dir, "traits.h"), traits)
    write_file(os.path.join(args.out_dir, "reflection.h"),
                     BANNER + REFLECTION_H + BANNER_END)
    write_file(os.path.join(args.out_dir, "reflection.cc"), reflection_cc)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
