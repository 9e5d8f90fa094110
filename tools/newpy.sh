# Source me: `w FILE <<'EOF' ... EOF` writes a Python file with the licence header prepended.
w() { { cat "$(git rev-parse --show-toplevel)/tools/license_header.txt"; cat; } > "$1"; }
