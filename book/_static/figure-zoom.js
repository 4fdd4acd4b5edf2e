// Figures of the executed chapters open at full size when tapped or clicked (on a phone a figure is
// drawn about 350 px wide): each output image becomes a link to itself. Sliders keep their own images.
document.addEventListener("DOMContentLoaded", function () {
  document.querySelectorAll("div.cell_output img").forEach(function (img) {
    if (img.closest("a") || img.closest(".frame-slider") || !img.src) return;
    var link = document.createElement("a");
    link.href = img.src;
    link.className = "figure-zoom";
    link.title = "Open the figure at full size";
    img.parentNode.insertBefore(link, img);
    link.appendChild(img);
  });
});
