#!/usr/bin/env python3
"""check_html.py REPORT.html: the report parses as balanced HTML (every non-void element closed in
order, inline SVG included), references nothing outside the file, and has its sections."""
import re
import sys
from html.parser import HTMLParser

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class Checker(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.ids, self.tags = [], [], set(), {}

    def where(self):
        return "line %d col %d" % self.getpos()

    def attrs_check(self, tag, attrs):
        self.tags[tag] = self.tags.get(tag, 0) + 1
        for k, v in attrs:
            v = v or ""
            if k == "id":
                self.ids.add(v)
            if k in ("src", "href", "xlink:href") and re.match(r"\s*(https?:|//|file:)", v, re.I):
                self.errors.append("%s: <%s %s=%r> fetches from outside the file" % (self.where(), tag, k, v[:60]))
            if k.startswith("on"):
                self.errors.append("%s: <%s> has an event attribute %s" % (self.where(), tag, k))
        if tag == "link" or (tag == "script" and any(k == "src" for k, _ in attrs)):
            self.errors.append("%s: <%s> loads an external resource" % (self.where(), tag))

    def handle_starttag(self, tag, attrs):
        self.attrs_check(tag, attrs)
        if tag not in VOID:
            self.stack.append((tag, self.where()))

    def handle_startendtag(self, tag, attrs):
        self.attrs_check(tag, attrs)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack:
            self.errors.append("%s: </%s> closes nothing" % (self.where(), tag))
        elif self.stack[-1][0] != tag:
            self.errors.append("%s: </%s> closes <%s> opened at %s" % (self.where(), tag, *self.stack[-1]))
            # resynchronise on the matching element if there is one
            names = [t for t, _ in self.stack]
            if tag in names:
                del self.stack[len(names) - 1 - names[::-1].index(tag):]
        else:
            self.stack.pop()


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_html.py REPORT.html")
    text = open(sys.argv[1], encoding="utf-8").read()
    p = Checker()
    p.feed(text)
    p.close()
    errors = list(p.errors)
    errors += ["unclosed <%s> opened at %s" % s for s in p.stack]
    if not text.startswith("<!DOCTYPE html>"):
        errors.append("no <!DOCTYPE html> at the start")
    if re.search(r"url\(\s*['\"]?(https?:|//)", text, re.I) or "@import" in text:
        errors.append("CSS fetches from outside the file")
    for i in ("hlr-curves", "hlr-eval", "hlr-automaton", "hlr-frames", "hlr-config"):
        if i not in p.ids:
            errors.append("no section #%s" % i)
    for tag, least in (("svg", 2), ("table", 1), ("details", 1), ("script", 1)):
        if p.tags.get(tag, 0) < least:
            errors.append("fewer than %d <%s> elements (%d)" % (least, tag, p.tags.get(tag, 0)))
    if p.tags.get("polyline", 0) == 0:
        errors.append("no learning curve line (<polyline>)")
    if errors:
        print("%s: %d problem(s)" % (sys.argv[1], len(errors)))
        for e in errors[:50]:
            print("  " + e)
        sys.exit(1)
    print("%s: well-formed, %d elements, %d svg, %d tables" % (sys.argv[1], sum(p.tags.values()), p.tags["svg"], p.tags["table"]))


if __name__ == "__main__":
    main()
