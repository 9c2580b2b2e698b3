// Reading a Markdown file's fenced code blocks, for the tests that run the examples of
// README.md and pkg/README.md (tests/node/markdown_examples.test.mjs in Node,
// tests/browser/markdown_examples.test.mjs in Chromium). Not a test file itself.

/** The fenced code blocks of a Markdown file: {info, code, line} (line of the opening fence). */
export function codeBlocks(markdown) {
  const blocks = [];
  const lines = markdown.split('\n');
  for (let i = 0; i < lines.length; i++) {
    const open = /^(\s*)(`{3,}|~{3,})\s*([^`]*)$/.exec(lines[i]);
    if (!open) continue;
    const [, indent, fence, info] = open;
    const body = [];
    let j = i + 1;
    while (j < lines.length && !lines[j].startsWith(indent + fence)) body.push(lines[j++].slice(indent.length));
    blocks.push({ info: info.trim(), code: body.join('\n'), line: i + 1 });
    i = j;
  }
  return blocks;
}
