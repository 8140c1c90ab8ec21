# Shared by scripts/test, scripts/demo and scripts/bench: create or refresh a virtual environment.
# ensure_env DIR CONSTRAINTS EXTRAS  -- DIR/bin/python exists afterwards with rbcad installed (editable)
# with EXTRAS, every package pinned by CONSTRAINTS.  A stamp (hash of the constraint file, of the extras and of
# pyproject.toml) makes a second call a no-op until one of them changes.
ensure_env() {
  local dir=$1 constraints=$2 extras=$3
  local stamp
  stamp=$( (cat "$constraints" pyproject.toml; echo "$extras") | sha256sum | cut -d' ' -f1)
  if [[ -x $dir/bin/python && -f $dir/.rbcad-stamp && $(cat "$dir/.rbcad-stamp") == "$stamp" ]]; then
    return 0
  fi
  echo "== preparing $dir (from $constraints)" >&2
  if [[ ! -x $dir/bin/python ]]; then
    "${PYTHON:-python3.11}" -m venv "$dir"
  fi
  "$dir/bin/python" -m pip install --quiet --disable-pip-version-check -c "$constraints" -e ".$extras" >&2
  echo "$stamp" > "$dir/.rbcad-stamp"
}
