// bench/viewer_overhead.sh: // A browser-like client without rendering: reads the event stream and, like the page, asks for the
// image after each frame event when no image request is in flight (keep-alive connections).
const url = process.argv[2];
let images = 0, frames = 0, inFlight = false, done = false;
const res = await fetch(url + 'api/events');
const reader = res.body.getReader();
const dec = new TextDecoder();
let buf = '';
while (!done) {
  const { value, done: end } = await reader.read();
  if (end) break;
  buf += dec.decode(value, { stream: true });
  let i;
  while ((i = buf.indexOf('\n\n')) >= 0) {
    const block = buf.slice(0, i); buf = buf.slice(i + 2);
    if (block.startsWith('event: frame')) {
      frames++;
      if (!inFlight) { inFlight = true; fetch(url + 'api/image.jpg').then(r => r.arrayBuffer()).then(() => { images++; inFlight = false; }).catch(() => { inFlight = false; }); }
    }
    if (block.startsWith('event: finished')) done = true;
  }
}
console.log(JSON.stringify({ frames, images }));
process.exit(0);
