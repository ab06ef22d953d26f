// Make the theme's "download source" buttons download the .ipynb file instead of opening it as raw JSON in a
// new tab (sphinx-book-theme renders them as plain links with target="_blank").
document.addEventListener("DOMContentLoaded", function () {
  document.querySelectorAll("a.btn-download-source-button, a.btn-download-notebook-button").forEach(function (a) {
    var name = a.getAttribute("href").split("/").pop();
    a.setAttribute("download", name);
    a.removeAttribute("target");
  });
});
