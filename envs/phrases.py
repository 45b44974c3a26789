"""Phrases to type and the character error rate.

The phrase set is generated here (no downloads): short everyday sentences assembled from word
lists this project wrote, lowercase letters and spaces, under 40 characters, deterministic.
`EVAL_PHRASES` is the fixed evaluation subset.
"""

from __future__ import annotations

import random

SUBJECTS = (
    "the cat",
    "my friend",
    "a bird",
    "the team",
    "our dog",
    "his sister",
    "the old man",
    "we",
    "they",
    "you",
    "the child",
    "her father",
    "a neighbour",
    "the doctor",
    "my aunt",
    "the driver",
    "a student",
    "the farmer",
    "his boss",
    "the baker",
)
VERBS = (
    "likes",
    "found",
    "sold",
    "wants",
    "needs",
    "painted",
    "carried",
    "cooked",
    "opened",
    "closed",
    "cleaned",
    "fixed",
    "bought",
    "moved",
    "saw",
    "lost",
    "kept",
    "made",
    "took",
    "brought",
    "watched",
    "packed",
)
OBJECTS = (
    "the red box",
    "a warm coat",
    "some bread",
    "the blue door",
    "a small boat",
    "the map",
    "two apples",
    "a new phone",
    "the garden",
    "an old chair",
    "the window",
    "a big cake",
    "the letter",
    "fresh fish",
    "the kitchen",
    "a green lamp",
    "the keys",
    "a quiet room",
    "the piano",
    "six eggs",
)
ENDINGS = (
    "",
    "",
    "",
    "today",
    "at night",
    "again",
    "last week",
    "in june",
    "after lunch",
    "slowly",
    "for fun",
    "on time",
    "at home",
    "by noon",
)
MAX_LENGTH = 39  # phrases are shorter than 40 characters
N_PHRASES = 600
N_EVAL = 50


def make_phrases(n: int = N_PHRASES, seed: int = 2025) -> list[str]:
    """`n` distinct phrases of fewer than 40 characters, the same for the same seed."""
    rng = random.Random(seed)
    phrases: list[str] = []
    seen: set[str] = set()
    while len(phrases) < n:
        words = [rng.choice(SUBJECTS), rng.choice(VERBS), rng.choice(OBJECTS), rng.choice(ENDINGS)]
        phrase = " ".join(w for w in words if w)
        if len(phrase) <= MAX_LENGTH and phrase not in seen:
            seen.add(phrase)
            phrases.append(phrase)
    return phrases


PHRASES = make_phrases()
EVAL_PHRASES = PHRASES[:N_EVAL]


def levenshtein(a: str, b: str) -> int:
    """Insertions, deletions and substitutions that turn a into b."""
    previous = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        current = [i]
        for j, cb in enumerate(b, 1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (ca != cb)))
        previous = current
    return previous[-1]


def cer(typed: str, target: str) -> float:
    """Character error rate: edit distance between typed and target text / target length."""
    if not target:
        raise ValueError("cer: the target text is empty")
    return levenshtein(typed, target) / len(target)
