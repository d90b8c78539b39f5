"""Reading and writing files: YAML problem files and HDF5 results.

The one façade for problem files::

    load_problem(path)                 read and check a file
    as_problem(problem_or_path)        a Problem as is, a path loaded (every public entry point)
    loads_problem(text, path=...)      the same from text (``path`` only names it in errors)
    dump_problem(problem) -> str       canonical YAML that loads back to an equal problem
    write_problem(problem, path)       dump atomically (temporary file + os.replace)
    problems_equal(a, b)               field-by-field equality (arrays included)

Layers: the model (:mod:`locsolve.problem`) knows no YAML; the reader
(:mod:`~locsolve.io.problem_file`) builds it from nodes; the writer
(:mod:`~locsolve.io.problem_writer`) dumps it and reads its text back with the reader.
"""

from locsolve.io.equal import problems_equal
from locsolve.io.problem_file import as_problem, as_problems, load_problem, loads_problem
from locsolve.io.problem_writer import dump_problem, write_problem

__all__ = ["as_problem", "as_problems", "dump_problem", "load_problem", "loads_problem", "problems_equal",
           "write_problem"]
