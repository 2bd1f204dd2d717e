"""What both oracles share: comparing a count with what the C++ test expects, and the verdict."""


def compare(name, counts, expected, mismatches):
    """Adds a line to `mismatches` for every expected key of `name` whose count differs."""
    for key, want in expected.items():
        if counts.get(key) != want:
            mismatches.append(f"{name}: {key} = {counts.get(key)!r}, the C++ test expects {want!r}")


def verdict(mismatches, check):
    """With --check: prints every mismatch and the result; returns the exit code."""
    if not check:
        return 0
    for m in mismatches:
        print("MISMATCH " + m)
    print("check: " + ("FAILED" if mismatches else "all expected values match"))
    return 1 if mismatches else 0
