"""What native code writes to stderr is captured at the descriptor; no C++ paths shown."""

from __future__ import annotations

import os

from gtctlc.robot.native_output import native_stderr, urdfdom_errors, without_source_paths

# What urdfdom printed for mass="nan" (pinocchio 3, cmeel urdfdom), verbatim.
URDFDOM = """Error:   Inertial: mass [nan] is not a float
         at line 380 in /project/urdfdom/urdf_parser/src/link.cpp
Error:   Could not parse inertial element for Link [link2]
         at line 519 in /project/urdfdom/urdf_parser/src/link.cpp
Error:   Inertial: mass [nan] is not a float
         at line 380 in /project/urdfdom/urdf_parser/src/link.cpp
"""
# What coal raised for a mesh it could not read, verbatim.
COAL = ('From file: /project/src/mesh_loader/assimp.cpp\nin function: void '
        'coal::internal::Loader::load(const std::string&)\nat line: 91\nmessage: Could not '
        'load resource /etc/shadow\nNo suitable reader found for the file format of file '
        '"/etc/shadow".\nHint: the mesh directory may be wrong.\n')


def test_native_lines_are_captured_and_the_rest_passed_on(capfd):
    with native_stderr() as native:
        os.write(2, (URDFDOM + "console_bridge: something else\n").encode())
    assert native.text.startswith("Error:   Inertial")
    assert capfd.readouterr().err == "console_bridge: something else\n"
    assert urdfdom_errors(native.text) == ["Inertial: mass [nan] is not a float",
                                           "Could not parse inertial element for Link [link2]"]


def test_messages_lose_their_source_paths():
    assert without_source_paths(COAL) == (
        'Could not load resource /etc/shadow No suitable reader found for the file format of '
        'file "/etc/shadow". Hint: the mesh directory may be wrong.')
    assert without_source_paths("x failed in /a/b/parser.hpp:12 badly") == (
        "x failed in <parser source> badly")
