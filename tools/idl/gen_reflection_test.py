#!/usr/bin/env python3
"""Unit tests of gen_reflection.py's IDL parser (python3 stdlib only).

Run: python3 tools/idl/gen_reflection_test.py [-v]  (registered in CTest by idl/CMakeLists.txt)
"""

import os
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # keep __pycache__ out of the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gen_reflection as g  # noqa: E402


class ParserTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return path

    def parse(self, text, extra=None):
        for name, body in (extra or {}).items():
            self.write(name, body)
        p = g.Parser([self.dir])
        p.parse_file(self.write("main.idl", text))
        return p

    def assert_error(self, text, fragment, extra=None):
        with self.assertRaises(g.IdlError) as cm:
            self.parse(text, extra)
        self.assertIn(fragment, str(cm.exception))

    def test_modules_names_and_escaped_members(self):
        p = self.parse("""
            // comment with struct { inside
            module a { module msg { module dds_ {
              module X_Constants { const uint8 A = 1; const string S = "x;y"; };
              /* block
                 comment */
              @final struct X_ { uint64 _sequence; string<4> s; unsigned long long u; };
              @final struct Y_ { X_ x; dds_::X_ y; a::msg::dds_::X_ z; ::a::msg::dds_::X_ w;
                                 sequence<X_> xs; X_ arr[2][3]; double m[9]; };
            }; }; };""")
        x, y = p.struct_order
        self.assertEqual(x.scoped, "a::msg::dds_::X_")
        self.assertEqual(x.c_name, "a_msg_dds__X_")
        self.assertEqual(x.desc, "a_msg_dds__X__desc")
        self.assertEqual([m.name for m in x.members], ["sequence", "s", "u"])
        self.assertEqual(x.members[1].type.bound, 4)
        self.assertEqual(x.members[2].type.name, "unsigned long long")
        self.assertTrue(all(m.type.struct is x for m in y.members[:4]))
        self.assertEqual(y.members[4].type.elem.struct, x)
        self.assertEqual(y.members[5].dims, [2, 3])
        self.assertEqual(p.constants["a::msg::dds_::X_Constants::S"], '"x;y"')

    def test_includes_parsed_once_in_dependency_order(self):
        base = "#ifndef B\n#define B\nmodule b { @final struct P_ { double x; }; };\n#endif\n"
        mid = '#include "base.idl"\nmodule m { @final struct Q_ { b::P_ p; }; };\n'
        p = self.parse('#include "mid.idl"\n#include "base.idl"\n'
                       "module t { @final struct R_ { m::Q_ q; b::P_ p; }; };",
                       {"base.idl": base, "mid.idl": mid})
        self.assertEqual([os.path.basename(f) for f in p.file_order],
                         ["base.idl", "mid.idl", "main.idl"])
        self.assertEqual([s.scoped for s in p.struct_order], ["b::P_", "m::Q_", "t::R_"])

    def test_rejections(self):
        self.assert_error("module a { struct X_ { int32 x; }; };", "@final")
        self.assert_error("module a { @appendable struct X_ { int32 x; }; };", "@appendable")
        self.assert_error("module a { @final struct X_ { @key int32 x; }; };", "@key")
        self.assert_error("module a { @final struct X_ { Y_ y; }; };", "unknown type 'Y_'")
        self.assert_error("module a { @final struct X_ { int32 new; }; };", "keyword")
        self.assert_error("module a { @final struct X_ { int32 x; int32 X; }; };", "duplicate")
        self.assert_error("module a { enum E { A }; };", "outside the supported")
        self.assert_error("module a { typedef long T; };", "outside the supported")
        self.assert_error("module a { @final struct X_ { sequence<sequence<int32>> s; }; };",
                          "sequences of sequences")
        self.assert_error("module a { @final struct X_ { wstring w; }; };", "wstring")
        self.assert_error("module a { @final struct X_ { long double d; }; };", "long double")
        self.assert_error("#if 1\n#endif\n", "unsupported preprocessor")
        self.assert_error('#include "nope.idl"\n', "not found")
        self.assert_error("module a { @final struct X_ { int32 x; };", "end of file")
        self.assert_error("module a { @final struct X_ { double m[0]; }; };", "positive")

    def test_ros2msg_definitions(self):
        p = self.parse("""
            module a { module msg { module dds_ {
              @final struct T_ { int32 sec; uint32 nanosec; };
              @final struct X_ { T_ t; string name; string<8> short_name; sequence<uint8> data;
                                 sequence<T_, 4> few; double m[3][3]; boolean ok; octet b; };
              @final struct Y_ { X_ x; sequence<X_> xs; T_ t; };
            }; }; };""")
        _, x, y = p.struct_order
        self.assertEqual(g.ros2_name(y), "a/msg/Y")
        self.assertEqual(g.ros2_definition(x),
                         "a/T t\nstring name\nstring<=8 short_name\nuint8[] data\n"
                         "a/T[<=4] few\nfloat64[9] m\nbool ok\nbyte b\n")
        # Dependencies once each, depth first, after the top-level definition (rosbag2's form).
        bar = "=" * 80 + "\n"
        self.assertEqual(g.ros2msg(y),
                         "a/X x\na/X[] xs\na/T t\n" + bar + "MSG: a/X\n" + g.ros2_definition(x)
                         + bar + "MSG: a/T\nint32 sec\nuint32 nanosec\n")

    def test_repository_idl_generates(self):
        idl_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "idl")
        files = sorted(os.path.join(idl_dir, f) for f in os.listdir(idl_dir) if f.endswith(".idl"))
        self.assertTrue(files)
        self.assertEqual(g.main(["--out-dir", self.dir, "-I", idl_dir] + files), 0)
        with open(os.path.join(self.dir, "traits.h"), encoding="utf-8") as f:
            traits = f.read()
        self.assertIn('kTypeName = "sensor_msgs::msg::dds_::Image_"', traits)
        self.assertIn("return &sensor_msgs_msg_dds__Image__desc;", traits)


if __name__ == "__main__":
    unittest.main()
