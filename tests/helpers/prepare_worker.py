"""One of several processes that prepare the same sweep at once: load the spec, open the
storage once, print "ready", wait for a line on stdin, then run the driver's `prepare`
(create or load the study, enqueue its grid) on the storage URL."""

import argparse
import sys

from sweeper.driver import prepare
from sweeper.spec import load_spec
from sweeper.study.store import open_storage


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("spec")
    args = ap.parse_args()
    spec = load_spec(args.spec)
    open_storage(args.url)  # the imports and the schema check, before the start signal
    print("ready", flush=True)
    sys.stdin.readline()
    prepare(spec, args.url)


if __name__ == "__main__":
    main()
