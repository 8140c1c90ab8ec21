# Shared by scripts/test, scripts/demo, scripts/corpus and scripts/bench: create or refresh a virtual environment.
# ensure_env DIR CONSTRAINTS EXTRAS  -- DIR/bin/python exists afterwards with rbcad installed (editable)
# with EXTRAS, every package pinned by CONSTRAINTS and compiled to bytecode.  A stamp (hash of the constraint file,
# of the extras, of the compilation and of pyproject.toml) makes a second call a no-op until one of them changes.
#
# The packages are installed by uv (pinned in constraints/tools.txt, itself installed by pip into .venv-uv): it
# resolves and downloads in parallel, 11 s for the CadQuery environment where pip takes about 3 minutes.  The same
# constraint files pin every package, so both installers give the same environment; where uv cannot be had, pip does it.

# The path of a uv executable, installed into .venv-uv on first use; nothing (status 1) if it cannot be had.
uv_path() {
  if [[ ! -x .venv-uv/bin/uv ]]; then
    "${PYTHON:-python3.11}" -m venv .venv-uv >&2 &&
      .venv-uv/bin/python -m pip install --quiet --disable-pip-version-check -r constraints/tools.txt >&2 ||
      return 1
  fi
  echo .venv-uv/bin/uv
}

ensure_env() {
  local dir=$1 constraints=$2 extras=$3
  local stamp uv
  stamp=$( (cat "$constraints" pyproject.toml; echo "$extras compiled") | sha256sum | cut -d' ' -f1)
  if [[ -x $dir/bin/python && -f $dir/.rbcad-stamp && $(cat "$dir/.rbcad-stamp") == "$stamp" ]]; then
    return 0
  fi
  echo "== preparing $dir (from $constraints)" >&2
  if [[ ! -x $dir/bin/python ]]; then
    "${PYTHON:-python3.11}" -m venv "$dir" || return 1
  fi
  if uv=$(uv_path); then
    # --compile-bytecode: uv leaves no .pyc (pip writes them), and where PYTHONDONTWRITEBYTECODE is set (as on this
    # machine) every interpreter then compiles what it imports: build123d 9.8 s instead of 4.9 s, sympy 2.5 s instead
    # of 0.6 s, measured in a fresh clone's .venv; for a test suite of hundreds of interpreters that was minutes
    "$uv" pip install --quiet --compile-bytecode --python "$dir/bin/python" -c "$constraints" -e ".$extras" >&2 || return 1
  else
    echo "   (uv could not be installed; pip installs $dir, which takes a few minutes)" >&2
    "$dir/bin/python" -m pip install --quiet --disable-pip-version-check -c "$constraints" -e ".$extras" >&2 ||
      return 1
  fi
  echo "$stamp" > "$dir/.rbcad-stamp"
}
