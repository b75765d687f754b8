// Loaded first: collects uncaught errors, failed resource loads, unhandled promise rejections
// and console.error calls into window.__mlempErrors, and shows them in the page's error banner
// (the browser test reads the list: a page with errors fails it).
(function () {
  'use strict';
  var errors = [];
  window.__mlempErrors = errors;
  function show(text) {
    errors.push(String(text));
    var box = document.getElementById('app-errors');
    if (box) {
      box.hidden = false;
      box.textContent = 'Error: ' + errors[errors.length - 1];
    }
  }
  window.addEventListener('error', function (e) {
    if (e.target && e.target !== window && (e.target.src || e.target.href)) {
      show('failed to load ' + (e.target.src || e.target.href));
    } else {
      show(e.message + (e.filename ? ' (' + e.filename + ':' + e.lineno + ')' : ''));
    }
  }, true);
  window.addEventListener('unhandledrejection', function (e) {
    show('unhandled rejection: ' + (e.reason && e.reason.message ? e.reason.message : e.reason));
  });
  var original = console.error;
  console.error = function () {
    show(Array.prototype.map.call(arguments, String).join(' '));
    return original.apply(console, arguments);
  };
})();
