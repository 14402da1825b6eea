// Outlines (outline.h): the line colour.
out vec4 color;
void main() { color = vec4(line_color, 1.0); }
