"""One message → classification facts, bare answers and instruction items."""

from __future__ import annotations

import itertools

from covillm.grounding import spatial
from covillm.grounding.clause_kinds import (
    bare_step,
    corrects,
    dismissal,
    first_index,
    merge_mentions,
    object_it,
    told_by_ordinal,
)
from covillm.grounding.continued import continued
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.ellipsis import QUANTIFIERS
from covillm.grounding.groups import (
    along,
    group_count,
    group_line,
    group_scope,
    id_headed,
    shared_count,
    side_scope,
)
from covillm.grounding.joins import join_clauses
from covillm.grounding.language import Clustered, Mention, Remaining
from covillm.grounding.locator import Locator
from covillm.grounding.mentioning import Mentioning
from covillm.grounding.mentions import NOUNS
from covillm.grounding.order import (
    IN_ORDER,
    ORDER_ALL,
    ORDER_NAMED,
    ORDER_REST,
    REVERSED,
)
from covillm.grounding.parse import DIRS, GENERIC, REL_TEXT, RELS, Clause
from covillm.grounding.resolve import Fact, Resolver, completed
from covillm.grounding.segment import SENTENCE
from covillm.grounding.vocabulary import Comparative, PluralNoun

_REGION_WORDS = frozenset({"half", "halves", "quadrant", "area", "region", "sector", "zone"})
"""Words that make two sides one region ("on the right side, lower half"), not two extremes."""


class Reading(Mentioning):
    """The per-message step of :class:`~covillm.grounding.grounder.Grounder`."""

    def _read_message(self, k: int, clauses: list[tuple[Clause, str]],
                      points: list[spatial.Point], resolve: Resolver, facts: list[Fact],
                      bare: list[tuple[int, Locator]],
                      instr_msgs: list[tuple[int, list[tuple[Clause, Mention | Locator]]]],
                      issues: list[Issue], unparsed: list[str], unparsed_names: set[str]) -> None:
        """Facts, bare answers and instruction items of message ``k``."""
        items: list[tuple[Clause, Mention | Locator]] = []
        prev_instr = False
        pending_first: Clause | None = None
        # "the one on the far left is the medium gear // grab that first": the part named last
        # in an earlier message, until this one names one
        last_mention: Mention | None = next((f.mention for f in reversed(facts)
                                             if f.msg < k and f.mention.noun), None)
        scope: Locator | None = None
        heading_line: Locator | None = None  # a line said as a sentence of its own
        carry: tuple[str, str | int] | None = None  # the row an "and" clause may go on in
        heading = ""  # "Bottom row: A on the left, B on the right": the row for the sentence
        seen: list[Mention] = []
        it_was: Mention | None = None  # what "it" stood for in the clause before
        it_rel: str | None = None  # and the relation it was said with
        listing_facts, listing_issues, listed = self._listing(clauses, points, k)
        facts.extend(listing_facts)
        issues.extend(listing_issues)
        join_clauses(clauses, listed)
        prev_start: int | None = None  # where the last instruction clause's items begin
        prev_locator: Locator | None = None  # the place the clause before said
        prev_sentence = sentence_no = 0
        prev_clause: Clause | None = None
        layout = False
        following = {id(a): (b, o) for (a, _), (b, o) in itertools.pairwise(clauses)}
        heads = id_headed(clauses)
        for c, opener in clauses:
            if opener in SENTENCE:
                sentence_no += 1
            if id(c) in listed or c.negated or dismissal(c.tokens):
                continue  # "..., not part 1": the correction itself says where it is
            if opener in SENTENCE:
                scope = heading_line
                # "There is a cluster of three on the left and one part by itself on the right.":
                # how the parts lie, no part's name
                layout = (c.tokens[0] == "there" and c.tokens[1:2] in (["is"], ["are"])) or (
                    c.tokens[0] in QUANTIFIERS and c.tokens[1:2] == ["part"]) or (
                    c.sort is not None and c.linker and not c.mentions)  # "Four parts are
                # grouped in the middle, and one part is by itself in the corner; that one is X",
                # "the parts run diagonally from the back right down to the front left"
            for m in c.mentions:
                if m.unknown:
                    _, iss = resolve(m)
                    if iss:
                        issues.append(iss)
            for w in c.unknown_words:
                if w.startswith("the "):  # "on the west edge": a place not read
                    issues.append(Issue(IssueCode.UNPARSED, f"I do not know where '{w}' is. Could "
                                        "you say it another way (for example 'the leftmost "
                                        "part')?", blocking=False))
                    continue
                rel = w in REL_TEXT.values()
                issues.append(Issue(
                    IssueCode.UNPARSED if rel else IssueCode.UNKNOWN_PART,
                    f"I do not understand '{w}' here. The parts I know are: "
                    f"{', '.join(self.catalog.names())}.", blocking=not rel))
            refs_now: list[Mention | int] = []
            for r in c.locator.refs:
                if (isinstance(r, Mention) and r.noun == "it" and it_was is not None
                        and opener in ("and", ",", ";") and c.locator.relation != it_rel):
                    r = it_was  # "X is to its left, and Y is to its right": the same "it"
                    # (the same relation again is a chain: "the part under that is ...")
                elif isinstance(r, Mention) and r.is_anaphor:
                    back = 1 if r.noun == "it" else 2
                    if len(seen) >= back:
                        r = seen[-back]
                    elif back == 1 and not seen and last_mention is not None:
                        r = last_mention  # "#3 is the big pin // and the pin left of it ..."
                elif isinstance(r, Mention) and r.demonstrative:
                    r = self._latest(r, seen)
                refs_now.append(r)
            said_it = [r for r, was in zip(refs_now, c.locator.refs, strict=True)
                       if isinstance(was, Mention) and was.noun == "it" and r is not was
                       and isinstance(r, Mention)]
            if said_it or opener in SENTENCE:
                it_was = said_it[0] if said_it else None
                it_rel = c.locator.relation
            c.locator.refs = refs_now
            # "the two gears are on the right", "the rectangular pins are both in the front row":
            # a kind said of several parts (see :mod:`~covillm.grounding.ellipsis`) is a scope
            topic = bool(c.mentions) and all(m.size is None and m.noun in NOUNS
                                              for m in c.mentions[:1]) and any(
                t in QUANTIFIERS for t in c.tokens)
            compared = [m for m in c.mentions if isinstance(m.size, Comparative)
                        and m.noun == "*"]
            if (len(c.mentions) == 2 and c.linker and len(compared) == 1 and c.locator.empty
                    and not instr_words(c)):
                # "the big gear is the larger part": a place by size, not a second name
                c.locator.size = (compared[0].size == "big", 1)
                c.locator.words.append(f"the {'bigger' if c.locator.size[0] else 'smaller'}")
                c.mentions = [m for m in c.mentions if m is not compared[0]]
                c.last = c.mentions[0] if c.last is compared[0] else c.last
            # "the pin at the top right is the small circular one": one part, two names
            if (len(c.mentions) == 2 and c.linker and "before" not in c.tokens
                    and "after" not in c.tokens and not any(m.unknown for m in c.mentions)):
                merged = merge_mentions(*c.mentions)
                if merged is not None:
                    c.mentions = [merged]
            elif (len(c.mentions) == 2 and not c.linker and not c.locator.empty
                  and c.mentions[0].size is None and not isinstance(c.mentions[0].noun, PluralNoun)
                  and self._canonical(c.mentions[1]) and not {"before", "after"} & set(c.tokens)):
                # "the gear in the bottom left medium gear" (speech, no "is"): one part, named
                # twice around its place
                merged = merge_mentions(*c.mentions)
                if merged is not None:
                    c.mentions = [c.mentions[1]]
            # "the gear is top left, it's the medium one": more words for the part just named;
            # "then the gear above it, which is medium": for the clause's own part
            # "the square pin next to it on the left, that's the small one": the pin, not "it"
            anaphor = last_mention is not None and last_mention.is_anaphor
            named = (prev_clause.mentions[-1] if prev_clause is not None and prev_clause.mentions
                     and (c.tokens[0] == "which" or anaphor) else last_mention)
            if (c.tokens[0] in ("it", "that", "this", "which") and c.linker and c.locator.empty
                    and len(c.mentions) == 1 and named is not None):
                last_mention = named
                merged = merge_mentions(last_mention, c.mentions[0])
                if merged is not None:
                    last_mention.size, last_mention.shape, last_mention.noun = (
                        merged.size, merged.shape, merged.noun)
                    continue
            instr = c.instr or (
                prev_instr and not c.linker and opener in (",", "and", "&", "then", "/"))
            located = not c.locator.empty
            targets = [m for m in c.mentions if not m.unknown]
            only_line = (located and c.locator.line is not None and c.locator.h is None
                         and c.locator.v is None and c.locator.ordinal is None
                         and c.locator.id is None and c.locator.relation is None)
            if (c.locator.cluster and not c.mentions and not instr
                    and c.locator.selectors == (Clustered(),)):
                scope = c.locator  # "In the cluster, the front right part is ..."
                prev_instr = instr
                continue
            if only_line and not c.mentions and not instr:
                scope = c.locator  # "In the top row, the left one is ..."
                nxt = following.get(id(c))
                if opener in SENTENCE and (nxt is None or nxt[1] in SENTENCE):
                    heading_line = c.locator  # "front row. big gear far left. ...": a heading
                prev_instr = instr
                continue
            side_line = side_scope(c, following.get(id(c)))
            if side_line is not None:
                # "Over on the right-hand side, the small gear is the one at the back": the line
                # on that side, for the place said next
                scope = Locator(words=list(c.locator.words), line=side_line)
                prev_instr = instr
                continue
            if only_line and c.asides:
                scope = c.locator  # "Top row: medium gear (left), big pin (right)."
                located = False
            group = group_line(c)
            if topic and located and c.locator.line is not None and len(c.mentions) == 1:
                scope = Locator(words=list(c.locator.words), line=c.locator.line)
                nxt = following.get(id(c))
                if opener in SENTENCE and (nxt is None or nxt[1] in SENTENCE) and c.linker:
                    heading_line = scope  # "There's a column of three pins on the right."
            if group is not None and (c.asides or (not c.mentions and not instr)
                                      or (topic and len(c.mentions) == 1)):
                # "the two on the left are A (top) and B (bottom)", "of the two upper parts, ..."
                scope = group_scope(c, group)
                nxt = following.get(id(c))
                if not c.asides and opener in SENTENCE and (nxt is None or nxt[1] in SENTENCE):
                    heading_line = scope  # "two rect pins up front. fat one on the right, ..."
                if not c.asides:
                    prev_instr = instr
                    continue
                located = False
            if (not c.mentions and c.tokens[0] in ("of", "among", "amongst")
                    and group_count(c) not in (None, len(points))):
                # "Of the three parts over by the wall, ...": a group not understood would leave
                # the places after it read over the whole layout; ask instead
                unparsed.append(" ".join(c.tokens))
                scope = None
                continue
            if scope is not None:
                for loc in [c.locator, *(a for _, a in c.asides)]:
                    if not loc.empty and loc.line is None and loc.group is None:
                        loc.line, loc.group = scope.line, scope.group
                        loc.cluster = loc.cluster or scope.cluster
            elif (carry is not None and (opener == "and" or heading == ":" or (
                    heading == "lead" and not c.linker)) and c.locator.line is None
                  and along(c.locator, carry)):
                c.locator.line = carry  # "the big pin on the left and the small pin on the right"
            if opener in SENTENCE:
                heading = "" if c.locator.line is None else ":" if ":" in c.tokens[:4] else (
                    "lead" if any(t in ("row", "column") for t in c.tokens[:3]) and not c.linker
                    else "")  # "Bottom row: A on the left, ...", "bottom row uh left one A, ..."
            if not heading or opener in SENTENCE:
                carry = (c.locator.line if not instr and located and c.locator.relation is None
                         and along(c.locator, c.locator) else None)
            for m, loc in c.asides:
                facts.append(Fact(m, loc, k))
            group_item = (only_line and len(targets) == 1 and targets[0].size is None  # ("a
                          and any(t in QUANTIFIERS for t in c.tokens))  # column of three pins")
            # "assemble the pin on the right first and the other pin then": an item, no fact
            other_kind = (instr and c.locator.selectors == (Remaining(),) and len(targets) == 1
                          and targets[0].size is None)
            if c.place_negated and located:
                if not instr:  # "the gear that is not on the left is ...": no place to read
                    unparsed.append(" ".join(c.tokens))
            elif located and len(targets) == 1 and not group_item and not other_kind:
                n = shared_count(c, targets[0], self._canonical(targets[0]))
                where = group_scope(c, group) if n and group is not None else c.locator
                facts.append(Fact(targets[0], where, k, several=n or 0))  # ("the two on the
                # left are small gears"); not "then the two pins in the row"
            elif located and len(targets) > 1:
                unparsed.append(" ".join(c.tokens))
                unparsed_names.update(n for n in map(self._canonical, c.mentions) if n)
            elif (located and not c.mentions and c.tokens[0] in ("which", "that", "who", "it")
                  and last_mention is not None):
                facts.append(Fact(last_mention, c.locator, k))  # "..., which is at the left"
            elif (located and not c.mentions and not instr and corrects(c.tokens)
                  and facts and facts[-1].msg == k):
                facts[-1].locator = c.locator  # "top left, sorry, I mean bottom left"
            elif (located and not c.mentions and not instr and opener == "," and facts
                  and facts[-1].msg == k and facts[-1].locator is prev_locator
                  and c.locator.relation is None and c.locator.id is None):
                split = (None if {*c.tokens, *(prev_clause.tokens if prev_clause else [])}
                         & _REGION_WORDS else
                         self._two_extremes(facts[-1].locator, c.locator, points))
                if split is not None:  # "the one farthest from me, over on the west edge"
                    issues.append(split)
                facts[-1].locator = facts[-1].locator.refined_by(c.locator)  # "top, in the middle"
            elif located and not c.mentions and not instr and not layout:
                bare.append((k, c.locator))
            elif (len(targets) == 1 and c.linker and not located and not instr
                  and (earlier := completed(targets[0], facts, k)) is not None):
                # "gear on the left, pin on the right. the gear is small, ...": more words for a
                # part placed before by its kind only
                earlier.mention.size = targets[0].size
                earlier.mention.shape = targets[0].shape or earlier.mention.shape
            elif targets and not located and not instr and not c.asides and id(c) not in heads:
                # a name with neither a place nor an instruction: never drop it silently (a
                # counted kind said alone, "both gears, ...", heads the names after it)
                unparsed.append(" ".join(c.tokens))
                unparsed_names.update(n for n in map(self._canonical, c.mentions) if n)
            if instr:
                step_only = bare_step(c.tokens, following.get(id(c)))
                n_items = len(items)
                rank = c.ranks[0] if c.ranks else None
                told = (told_by_ordinal(rank, facts)
                        if rank is not None and rank > 0 and not c.mentions and not located
                        and not c.numbers and ({"one", "part", "piece"} & set(c.tokens)
                                               or c.tokens[-2:-1] == ["the"]) else None)
                if told is not None:
                    # "the third part of the top row is X ... assemble the third one": the part
                    # that rank named, not the third step; "the third one first": then the
                    # last ordering word is its step
                    c.position = (None if len(c.ranks) == 1 else
                                  {1: "first", -1: "last"}.get(c.ranks[-1], c.ranks[-1]))
                    items.append((c, told))
                if (c.position is not None and not targets and not c.numbers
                        and not (located and not c.mentions)):
                    pending_first = c
                if targets and c.locator.selectors == (Remaining(),) and any(
                        t in ("after", "before", "then") for t in c.tokens):
                    # "do the other one after the circular pin": two items, in the text's order
                    here: list[tuple[Clause, Mention | Locator]] = [(c, m) for m in targets]
                    rest_first = first_index(c.tokens, GENERIC) < first_index(
                        c.tokens, {m.noun for m in targets if m.noun})
                    items.extend([(c, c.locator), *here] if rest_first else [*here, (c, c.locator)])
                elif (targets and c.tokens[0] in ("it", "that", "this") and last_mention is not None
                      and last_mention not in targets and (set(c.tokens) & {"before", "after"})):
                    # "It goes in before both pins": the part named before, then (or after) these
                    here = [(c, m) for m in targets]
                    before = first_index(c.tokens, {"before"}) < first_index(c.tokens, {"after"})
                    items.extend([(c, last_mention), *here] if before else
                                 [*here, (c, last_mention)])
                elif (targets and c.tokens[0] in ("after", "before") and last_mention is not None
                      and last_mention not in targets and object_it(c.tokens)):
                    # "After the medium gear on top put it": the part named before goes after
                    # (before) the one this clause names
                    here = [(c, m) for m in targets]
                    it: tuple[Clause, Mention | Locator] = (c, last_mention)
                    items.extend([*here, it] if c.tokens[0] == "after" else [it, *here])
                elif targets:
                    for m in targets:
                        items.append((c, m))
                elif located and not c.mentions and not (
                        c.locator.remaining and ORDER_REST.search(" ".join(c.tokens))):
                    if group is not None:  # "assemble the bottom two from right to left"
                        c.locator = Locator(words=list(c.locator.words), line=group)
                    items.append((c, c.locator))  # not "then the other two": the rest
                elif (not c.mentions and not located and not c.numbers
                      and (not items or step_only)
                      and last_mention is not None and not IN_ORDER.search(" ".join(c.tokens))
                      and (any(t in ("it", "that", "this") for t in c.tokens) or step_only)
                      and (c.instr or step_only or c.position is not None)):  # (not "..., I
                    items.append((c, last_mention))  # will send it later"): "assemble just that
                    # one", "Install first."
                elif c.numbers and not c.mentions:
                    for n in c.numbers:  # "assemble 3, 1, 4"
                        items.append((c, Locator(words=[f"part {n}"], id=n)))
                if (c.tokens[0] == "after" and opener not in SENTENCE and len(items) > n_items
                        and prev_start is not None and prev_start < n_items
                        and prev_sentence == sentence_no):
                    # "assemble the small gear, ..., after the big circular pin": this clause's
                    # parts come before the item said just before it
                    items[prev_start:] = [*items[n_items:], *items[prev_start:n_items]]
                if len(items) > n_items:
                    prev_start, prev_sentence = n_items, sentence_no
                if len(items) == n_items and any(t in GENERIC for t in c.tokens) and not (
                        ORDER_REST.search(" ".join(c.tokens))):
                    unparsed.append(" ".join(c.tokens))  # "... and the other one"
                if pending_first is c and len(items) > n_items:
                    pending_first = None  # "assemble it first": the step is its own item's
                if pending_first is not None and pending_first is not c and items:
                    # "First, the gear": the marker applies to the next item
                    last = items[-1][0]
                    if last.position is None:
                        last.position = pending_first.position
                    pending_first = None
            if (not instr and c.numbers and not c.mentions and c.locator.empty
                    and prev_clause is not None and prev_clause.locator.id is not None
                    and any(isinstance(t, PluralNoun) for t in prev_clause.tokens)):
                unparsed.append(" ".join(c.tokens))  # "small gears 1 and 3": a bare 3
            prev_locator = c.locator
            prev_clause = c
            if c.last is not None:
                last_mention = c.last
            for said in [*c.locator.refs, *c.mentions]:
                if isinstance(said, Mention) and not said.unknown and not said.is_anaphor:
                    name = self._canonical(said) or said.text
                    seen[:] = [x for x in seen if (self._canonical(x) or x.text) != name]
                    seen.append(said)
            prev_instr = instr
        facts.extend(continued(items, facts, points, k, self.tol))
        whole = " ".join(" ".join(c.tokens) for c, _ in clauses)
        sorted_by = any(c.sort and id(c) not in listed for c, _ in clauses)
        if items or sorted_by or ((ORDER_ALL.search(whole) or IN_ORDER.search(whole)
                                   or ORDER_NAMED.search(whole) or REVERSED.search(whole))
                                  and any(c.instr for c, _ in clauses)):
            instr_msgs.append((k, items))
        for c, _ in clauses:
            if not c.mentions and c.locator.empty and c.instr is False and not c.negated and any(
                t in DIRS | RELS for t in c.tokens
            ):
                unparsed.append(" ".join(c.tokens))



def instr_words(c: Clause) -> bool:
    """Whether the clause says to do something (a verb or an ordering word)."""
    return c.instr or c.position is not None
