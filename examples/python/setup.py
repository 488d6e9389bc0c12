"""Build step of the imucal package (the metadata is in pyproject.toml).

When the environment variable IMUCAL_C_LIBRARY_BUNDLE names a shared libimucal_c (e.g.
build/capi/libimucal_c.so.1 of a CMake build, or /usr/local/lib/libimucal_c.so.1), the file is
copied into the package as imucal/libimucal_c.so and the wheel is marked platform-specific;
the installed package then loads that copy (unless IMUCAL_C_LIBRARY overrides it). A name
that is not a readable file stops the build with an error naming it. Without the variable the
package is pure Python and finds the library at run time (IMUCAL_C_LIBRARY or the system's
dynamic loader).
"""
import os
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

BUNDLE_ENV = "IMUCAL_C_LIBRARY_BUNDLE"


def _bundle():
    path = os.environ.get(BUNDLE_ENV, "")
    if not path:
        return None
    if not os.path.isabs(path) and os.environ.get("PWD"):
        # pip runs this script in the package's directory: a relative name is taken from
        # the directory pip was started in.
        path = os.path.join(os.environ["PWD"], path)
    if not os.path.isfile(path):
        raise SystemExit("imucal: %s=%s is not a file (give the path of the shared libimucal_c, "
                         "e.g. build/capi/libimucal_c.so.1)" % (BUNDLE_ENV, path))
    with open(path, "rb") as f:
        if f.read(4) != b"\x7fELF":
            raise SystemExit("imucal: %s=%s is not a shared library (no ELF header)"
                             % (BUNDLE_ENV, path))
    return os.path.realpath(path)


class BuildPyBundling(build_py):
    """build_py that also copies the library named by IMUCAL_C_LIBRARY_BUNDLE into the package."""

    def run(self):
        super().run()
        lib = _bundle()
        if lib:
            dest = os.path.join(self.build_lib, "imucal", "libimucal_c.so")
            self.announce("bundling %s as %s" % (lib, dest), level=2)
            shutil.copyfile(lib, dest)
            os.chmod(dest, 0o755)


class BinaryDistribution(Distribution):
    """A platform wheel when a library is bundled (it holds machine code)."""

    def has_ext_modules(self):
        return _bundle() is not None


setup(cmdclass={"build_py": BuildPyBundling}, distclass=BinaryDistribution)
